#pragma once
/// Double-precision interval arithmetic with outward rounding, for the certificate
/// (certify/certify.h). Not in the paper.
///
/// Rounding: every operation is computed in round-to-nearest and its end points are then moved
/// one ulp outward (NextDown on the lower end, NextUp on the upper end). IEEE 754 makes +, −, ×,
/// ÷ and sqrt correctly rounded, so the round-to-nearest result is within half an ulp of the
/// exact one and one ulp outward always contains it (also for subnormal results; an overflow to
/// ±inf keeps its side). This was chosen over fesetround because it needs no change of the
/// floating-point environment: it is thread-safe, cannot be undone by a library call, and does
/// not depend on the compiler honouring FENV_ACCESS (GCC does not). It costs one ulp of width per
/// operation. Preconditions checked at compile time: IEEE 754 doubles and FLT_EVAL_METHOD == 0
/// (SSE2, no x87 excess precision). The library is compiled with -ffp-contract=off
/// (verify/CMakeLists.txt) so no multiply-add is fused behind the widening's back.
///
/// sin and cos are valid enclosures: the argument is reduced by k·π/2 with an enclosure of π
/// ([M_PI, NextUp(M_PI)], checked against MPFR in the tests), the reduced value (|r| ≤ π/4 + tiny)
/// goes into Taylor series of degree 21/22 evaluated in interval arithmetic with the Lagrange
/// remainder |r|^n/n! added; an interval argument takes the hull of its end points' enclosures
/// and ±1 when it may contain an extremum (π/2 + kπ for sin, kπ for cos, tested conservatively).
/// NaN anywhere gives the entire line; division by an interval containing 0 too.

#include <cfloat>
#include <cmath>
#include <limits>
#include <string>

namespace lyapac::certify {

#if defined(__FAST_MATH__)
#error \
    "certify/interval.h: -ffast-math / -Ofast break outward rounding (finite-math and flush-to-zero assumptions); build the certificate code without them"
#endif

static_assert(std::numeric_limits<double>::is_iec559, "interval.h needs IEEE 754 doubles");
static_assert(FLT_EVAL_METHOD == 0, "interval.h needs double evaluation without excess precision");

/// Checks at run time what the compile-time checks cannot: round-to-nearest, and on x86 the SSE
/// control bits flush-to-zero (FTZ) and denormals-are-zero (DAZ) clear (a library or a
/// -ffast-math object linked in can set them; subnormal results flushed to 0 break the one-ulp
/// argument). True when sound; else false with the reason in *why.
bool FloatingPointEnvironmentIsSound(std::string* why);

/// The next double above x (x for +inf and NaN).
double NextUp(double x);
/// The next double below x (x for −inf and NaN).
double NextDown(double x);

/// A closed interval [lo, hi] of reals, lo ≤ hi (an empty interval is never formed).
struct Interval {
  double lo = 0.0;
  double hi = 0.0;

  Interval() = default;
  /// The point interval [x, x] (exact: x is a double).
  Interval(double x) : lo(x), hi(x) {}  // NOLINT: implicit, as for a number
  Interval(double l, double h) : lo(l), hi(h) {}

  /// [−inf, +inf].
  static Interval Entire();
  /// An enclosure of π.
  static Interval Pi();

  double mid() const { return lo + 0.5 * (hi - lo); }
  /// Upper bound of hi − lo.
  double width() const;
  /// max(|lo|, |hi|) (exact).
  double mag() const { return std::fmax(std::fabs(lo), std::fabs(hi)); }
  /// min |x| over the interval (exact).
  double mig() const;
  bool contains(double x) const { return lo <= x && x <= hi; }
  bool contains_zero() const { return lo <= 0.0 && 0.0 <= hi; }
  bool is_finite() const { return std::isfinite(lo) && std::isfinite(hi); }
  /// "[lo, hi]" with 17 significant digits.
  std::string ToString() const;
};

Interval operator+(const Interval& a, const Interval& b);
Interval operator-(const Interval& a, const Interval& b);
Interval operator-(const Interval& a);
Interval operator*(const Interval& a, const Interval& b);
/// Entire() when b contains 0.
Interval operator/(const Interval& a, const Interval& b);
inline Interval& operator+=(Interval& a, const Interval& b) { return a = a + b; }
inline Interval& operator-=(Interval& a, const Interval& b) { return a = a - b; }
inline Interval& operator*=(Interval& a, const Interval& b) { return a = a * b; }

/// {x² : x ∈ a} (tighter than a·a when a contains 0).
Interval Sqr(const Interval& a);
/// √ over a ∩ [0, ∞); Entire() when a.hi < 0.
Interval Sqrt(const Interval& a);
/// {|x| : x ∈ a}.
Interval Abs(const Interval& a);
/// Smallest interval containing a and b.
Interval Hull(const Interval& a, const Interval& b);
/// {max(x, y)} (monotone in both).
Interval Max(const Interval& a, const Interval& b);
/// Enclosure of {sin x : x ∈ a}.
Interval Sin(const Interval& a);
/// Enclosure of {cos x : x ∈ a}.
Interval Cos(const Interval& a);

}  // namespace lyapac::certify
