#include "certify/interval.h"

#include <cfenv>
#if defined(__SSE2__)
#include <xmmintrin.h>
#endif

#include <algorithm>
#include <array>
#include <bit>
#include <cstdint>
#include <cstdio>
#include <numbers>

namespace lyapac::certify {

bool FloatingPointEnvironmentIsSound(std::string* why) {
  if (std::fegetround() != FE_TONEAREST) {
    if (why) *why = "the floating-point rounding mode is not round-to-nearest";
    return false;
  }
#if defined(__SSE2__)
  const unsigned csr = _mm_getcsr();
  if (csr & (1u << 15)) {
    if (why) *why = "flush-to-zero (MXCSR FTZ) is set: subnormal results would be flushed to 0";
    return false;
  }
  if (csr & (1u << 6)) {
    if (why) *why = "denormals-are-zero (MXCSR DAZ) is set: subnormal inputs would read as 0";
    return false;
  }
#endif
  return true;
}

double NextUp(double x) {
  if (std::isnan(x) || x == std::numeric_limits<double>::infinity()) return x;
  if (x == 0.0) return std::numeric_limits<double>::denorm_min();
  const auto bits = std::bit_cast<std::uint64_t>(x);
  return std::bit_cast<double>(x > 0.0 ? bits + 1 : bits - 1);
}

double NextDown(double x) { return -NextUp(-x); }

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// [NextDown(lo), NextUp(hi)] of round-to-nearest end points; NaN → entire.
Interval Widen(double lo, double hi) {
  if (std::isnan(lo) || std::isnan(hi)) return Interval::Entire();
  return {NextDown(lo), NextUp(hi)};
}

}  // namespace

Interval Interval::Entire() { return {-kInf, kInf}; }

Interval Interval::Pi() {
  // M_PI = 3.141592653589793115997963… < π < NextUp(M_PI) (checked against MPFR in the tests).
  return {std::numbers::pi, NextUp(std::numbers::pi)};
}

double Interval::width() const { return NextUp(hi - lo); }

double Interval::mig() const {
  if (contains_zero()) return 0.0;
  return std::fmin(std::fabs(lo), std::fabs(hi));
}

std::string Interval::ToString() const {
  char buf[80];
  std::snprintf(buf, sizeof buf, "[%.17g, %.17g]", lo, hi);
  return buf;
}

Interval operator+(const Interval& a, const Interval& b) { return Widen(a.lo + b.lo, a.hi + b.hi); }

Interval operator-(const Interval& a, const Interval& b) { return Widen(a.lo - b.hi, a.hi - b.lo); }

Interval operator-(const Interval& a) { return {-a.hi, -a.lo}; }

Interval operator*(const Interval& a, const Interval& b) {
  // Point operands that are 0 give exactly 0 (0 × inf does not occur for finite intervals).
  if ((a.lo == 0.0 && a.hi == 0.0) || (b.lo == 0.0 && b.hi == 0.0)) return {0.0, 0.0};
  const double p1 = a.lo * b.lo, p2 = a.lo * b.hi, p3 = a.hi * b.lo, p4 = a.hi * b.hi;
  return Widen(std::min({p1, p2, p3, p4}), std::max({p1, p2, p3, p4}));
}

Interval operator/(const Interval& a, const Interval& b) {
  if (b.contains_zero()) return Interval::Entire();
  const double p1 = a.lo / b.lo, p2 = a.lo / b.hi, p3 = a.hi / b.lo, p4 = a.hi / b.hi;
  return Widen(std::min({p1, p2, p3, p4}), std::max({p1, p2, p3, p4}));
}

Interval Sqr(const Interval& a) {
  const double l = a.mig(), h = a.mag();
  const Interval r = Widen(l * l, h * h);
  return {std::max(r.lo, 0.0), r.hi};
}

Interval Sqrt(const Interval& a) {
  if (a.hi < 0.0 || std::isnan(a.lo) || std::isnan(a.hi)) return Interval::Entire();
  const double l = std::max(a.lo, 0.0);
  const Interval r = Widen(std::sqrt(l), std::sqrt(a.hi));
  return {std::max(r.lo, 0.0), r.hi};
}

Interval Abs(const Interval& a) { return {a.mig(), a.mag()}; }

Interval Hull(const Interval& a, const Interval& b) {
  return {std::min(a.lo, b.lo), std::max(a.hi, b.hi)};
}

Interval Max(const Interval& a, const Interval& b) {
  return {std::max(a.lo, b.lo), std::max(a.hi, b.hi)};
}

namespace {

constexpr int kTaylorTerms = 11;  // sin up to r^21, cos up to r^20; remainders r^23/23!, r^22/22!

// Enclosures of 1/n! for n = 0 … 2·kTaylorTerms + 1, by repeated outward-rounded division.
const std::array<Interval, 2 * kTaylorTerms + 2>& InverseFactorials() {
  static const std::array<Interval, 2 * kTaylorTerms + 2> f = [] {
    std::array<Interval, 2 * kTaylorTerms + 2> a;
    a[0] = Interval(1.0);
    for (int n = 1; n < static_cast<int>(a.size()); ++n) a[n] = a[n - 1] / Interval(n);
    return a;
  }();
  return f;
}

// sin r for a thin r with |r| ≤ 0.8: Horner over r² plus the Lagrange remainder |r|^23/23!.
Interval SinReduced(const Interval& r) {
  const auto& f = InverseFactorials();
  const Interval r2 = Sqr(r);
  Interval acc = f[2 * kTaylorTerms - 1];
  for (int n = kTaylorTerms - 2; n >= 0; --n) {
    acc = f[2 * n + 1] - r2 * acc;  // Σ (−1)^n r^{2n} / (2n+1)!
  }
  const double m = r.mag();
  double rem = 1.0;
  for (int i = 0; i < 2 * kTaylorTerms + 1; ++i) rem = NextUp(rem * m);
  rem = NextUp(rem * f[2 * kTaylorTerms + 1].hi);
  return r * acc + Interval(-rem, rem);
}

// cos r for a thin r with |r| ≤ 0.8: Horner over r² plus the remainder |r|^22/22!.
Interval CosReduced(const Interval& r) {
  const auto& f = InverseFactorials();
  const Interval r2 = Sqr(r);
  Interval acc = f[2 * kTaylorTerms - 2];
  for (int n = kTaylorTerms - 2; n >= 0; --n) acc = f[2 * n] - r2 * acc;
  const double m = r.mag();
  double rem = 1.0;
  for (int i = 0; i < 2 * kTaylorTerms; ++i) rem = NextUp(rem * m);
  rem = NextUp(rem * f[2 * kTaylorTerms].hi);
  return acc + Interval(-rem, rem);
}

// Enclosures of sin x and cos x at one double x: x = k·π/2 + r, the quadrant from k mod 4.
void SinCosPoint(double x, Interval* s, Interval* c) {
  if (!std::isfinite(x) || std::fabs(x) > 1e8) {  // reduction would lose all accuracy
    *s = *c = Interval(-1.0, 1.0);
    return;
  }
  const double k = std::nearbyint(x / (0.5 * std::numbers::pi));
  const Interval half_pi = Interval::Pi() * Interval(0.5);
  const Interval r = Interval(x) - Interval(k) * half_pi;
  const Interval sr = SinReduced(r), cr = CosReduced(r);
  const long q = static_cast<long>(std::fmod(k, 4.0) + 4.0) % 4;
  switch (q) {
    case 0:
      *s = sr, *c = cr;
      break;
    case 1:
      *s = cr, *c = -sr;
      break;
    case 2:
      *s = -sr, *c = -cr;
      break;
    default:
      *s = -cr, *c = sr;
      break;
  }
}

Interval Clamp1(const Interval& a) { return {std::max(a.lo, -1.0), std::min(a.hi, 1.0)}; }

// Hull of the end points' enclosures, widened to ±1 where a critical point (shift + jπ, j
// integer; j even a maximum, odd a minimum) may lie in a.
Interval Periodic(const Interval& a, const Interval& end_lo, const Interval& end_hi, double shift) {
  Interval out = Hull(end_lo, end_hi);
  const Interval t = (a - Interval::Pi() * Interval(shift)) / Interval::Pi();
  for (double j = std::ceil(t.lo); j <= std::floor(t.hi); j += 1.0) {
    if (std::fmod(std::fabs(j), 2.0) == 0.0) {
      out.hi = 1.0;
    } else {
      out.lo = -1.0;
    }
  }
  return Clamp1(out);
}

}  // namespace

Interval Sin(const Interval& a) {
  if (!a.is_finite() || a.hi - a.lo >= 6.0) return {-1.0, 1.0};
  Interval s_lo, c_lo, s_hi, c_hi;
  SinCosPoint(a.lo, &s_lo, &c_lo);
  SinCosPoint(a.hi, &s_hi, &c_hi);
  return Periodic(a, s_lo, s_hi, 0.5);
}

Interval Cos(const Interval& a) {
  if (!a.is_finite() || a.hi - a.lo >= 6.0) return {-1.0, 1.0};
  Interval s_lo, c_lo, s_hi, c_hi;
  SinCosPoint(a.lo, &s_lo, &c_lo);
  SinCosPoint(a.hi, &s_hi, &c_hi);
  return Periodic(a, c_lo, c_hi, 0.0);
}

}  // namespace lyapac::certify
