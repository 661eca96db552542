#pragma once
/// MPFI numbers for the re-check of a certificate (certify/certify_check.h) and nothing else: an
/// RAII interval over MPFR whose every operation rounds outward at the re-check's precision.
/// Internal to the re-check (namespace lyapac::recheck); it shares no code with the prover's
/// double intervals (certify/interval.h). Not in the paper.

#include <mpfi.h>

#include <algorithm>
#include <string>

namespace lyapac::recheck {

/// The MPFR precision of every Mi created on this thread (CheckOptions::precision_bits).
inline thread_local mpfr_prec_t g_precision = 128;

/// An MPFI interval. Every operation encloses the exact result (outward rounding).
class Mi {
 public:
  Mi() { mpfi_init2(v_, g_precision); }
  Mi(double x) : Mi() { mpfi_set_d(v_, x); }  // NOLINT: implicit, as for a number
  /// [lo, hi] (lo ≤ hi; both doubles, exact).
  Mi(double lo, double hi) : Mi() { mpfi_interv_d(v_, lo, hi); }
  Mi(const Mi& o) : Mi() { mpfi_set(v_, o.v_); }
  Mi& operator=(const Mi& o) {
    mpfi_set(v_, o.v_);
    return *this;
  }
  ~Mi() { mpfi_clear(v_); }

  mpfi_ptr raw() { return v_; }
  mpfi_srcptr raw() const { return v_; }

  /// The end points, rounded outward to doubles.
  double lo() const { return End(true); }
  double hi() const { return End(false); }
  /// A double near the midpoint (not rigorous: for guesses only).
  double mid() const { return 0.5 * lo() + 0.5 * hi(); }
  /// max |x| over the interval, rounded up; min |x|, rounded down.
  double mag() const { return std::max(-lo(), hi()); }
  double mig() const { return lo() > 0.0 ? lo() : (hi() < 0.0 ? -hi() : 0.0); }
  bool positive() const { return mpfi_is_strictly_pos(v_) > 0; }
  bool negative() const { return mpfi_is_strictly_neg(v_) > 0; }
  /// Both end points are exactly 0: the enclosed real is 0.
  bool exactly_zero() const { return mpfi_is_zero(v_) > 0; }

  friend Mi operator+(const Mi& a, const Mi& b) { return Op(mpfi_add, a, b); }
  friend Mi operator-(const Mi& a, const Mi& b) { return Op(mpfi_sub, a, b); }
  friend Mi operator*(const Mi& a, const Mi& b) { return Op(mpfi_mul, a, b); }
  friend Mi operator/(const Mi& a, const Mi& b) { return Op(mpfi_div, a, b); }
  friend Mi operator-(const Mi& a) { return Un(mpfi_neg, a); }
  friend Mi Sqr(const Mi& a) { return Un(mpfi_sqr, a); }
  friend Mi Sqrt(const Mi& a) { return Un(mpfi_sqrt, a); }
  friend Mi Sin(const Mi& a) { return Un(mpfi_sin, a); }
  friend Mi Cos(const Mi& a) { return Un(mpfi_cos, a); }
  friend Mi Abs(const Mi& a) { return Un(mpfi_abs, a); }
  friend Mi Log(const Mi& a) { return Un(mpfi_log, a); }
  friend Mi Log1p(const Mi& a) { return Un(mpfi_log1p, a); }
  /// {max(x, y) : x ∈ a, y ∈ b} = [max(a.lo, b.lo), max(a.hi, b.hi)], exact in MPFR.
  friend Mi Max(const Mi& a, const Mi& b) {
    Mi r;
    mpfr_t la, lb, ha, hb;
    for (mpfr_ptr p : {la, lb, ha, hb}) mpfr_init2(p, mpfi_get_prec(r.v_) + 64);
    mpfi_get_left(la, a.v_);
    mpfi_get_left(lb, b.v_);
    mpfi_get_right(ha, a.v_);
    mpfi_get_right(hb, b.v_);
    mpfr_max(la, la, lb, MPFR_RNDD);
    mpfr_max(ha, ha, hb, MPFR_RNDU);
    mpfi_interv_fr(r.v_, la, ha);
    for (mpfr_ptr p : {la, lb, ha, hb}) mpfr_clear(p);
    return r;
  }
  /// An enclosure of π.
  static Mi Pi() {
    Mi r;
    mpfi_const_pi(r.v_);
    return r;
  }

 private:
  double End(bool left) const {
    mpfr_t e;
    mpfr_init2(e, mpfi_get_prec(v_));
    if (left) {
      mpfi_get_left(e, v_);
    } else {
      mpfi_get_right(e, v_);
    }
    const double d = mpfr_get_d(e, left ? MPFR_RNDD : MPFR_RNDU);
    mpfr_clear(e);
    return d;
  }
  template <typename F>
  static Mi Op(F f, const Mi& a, const Mi& b) {
    Mi r;
    f(r.v_, a.v_, b.v_);
    return r;
  }
  template <typename F>
  static Mi Un(F f, const Mi& a) {
    Mi r;
    f(r.v_, a.v_);
    return r;
  }
  mpfi_t v_;
};

// In-place operations for the inner loops (no allocation).
inline void Mul(Mi& r, const Mi& a, const Mi& b) { mpfi_mul(r.raw(), a.raw(), b.raw()); }
/// r += a·b, with t as scratch.
inline void AddMul(Mi& r, const Mi& a, const Mi& b, Mi& t) {
  mpfi_mul(t.raw(), a.raw(), b.raw());
  mpfi_add(r.raw(), r.raw(), t.raw());
}
inline void SetZero(Mi& r) { mpfi_set_si(r.raw(), 0); }

}  // namespace lyapac::recheck
