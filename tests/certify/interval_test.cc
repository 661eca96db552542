// certify/interval.h against MPFR (200-bit) values: every enclosure contains the exact result,
// rounding is outward, sin/cos are valid at points, over intervals and around their extrema.
#include "certify/interval.h"

#include <gtest/gtest.h>

#include <cfenv>
#if defined(__SSE2__)
#include <xmmintrin.h>
#endif
#include <mpfr.h>

#include <cmath>
#include <numbers>
#include <random>

namespace {

using lyapac::certify::Interval;

// RAII MPFR value at 200 bits.
struct Big {
  mpfr_t v;
  Big() { mpfr_init2(v, 200); }
  explicit Big(double x) : Big() { mpfr_set_d(v, x, MPFR_RNDN); }
  ~Big() { mpfr_clear(v); }
  Big(const Big&) = delete;
  Big& operator=(const Big&) = delete;
};

// lo ≤ exact ≤ hi.
::testing::AssertionResult Contains(const Interval& a, const Big& exact) {
  if (mpfr_cmp_d(exact.v, a.lo) >= 0 && mpfr_cmp_d(exact.v, a.hi) <= 0) {
    return ::testing::AssertionSuccess();
  }
  return ::testing::AssertionFailure()
         << a.ToString() << " misses " << mpfr_get_d(exact.v, MPFR_RNDN);
}

// The run-time half of the preconditions: round-to-nearest and, on x86, FTZ and DAZ clear (the
// interval code refuses to run otherwise; certify_test checks that Certify does).
TEST(Interval, FloatingPointEnvironmentIsCheckedAtRunTime) {
  std::string why;
  EXPECT_TRUE(lyapac::certify::FloatingPointEnvironmentIsSound(&why)) << why;
  ASSERT_EQ(std::fesetround(FE_UPWARD), 0);
  EXPECT_FALSE(lyapac::certify::FloatingPointEnvironmentIsSound(&why));
  EXPECT_NE(why.find("round-to-nearest"), std::string::npos) << why;
  std::fesetround(FE_TONEAREST);
#if defined(__SSE2__)
  const unsigned csr = _mm_getcsr();
  _mm_setcsr(csr | (1u << 15));  // FTZ
  EXPECT_FALSE(lyapac::certify::FloatingPointEnvironmentIsSound(&why));
  EXPECT_NE(why.find("flush-to-zero"), std::string::npos) << why;
  _mm_setcsr(csr | (1u << 6));  // DAZ
  EXPECT_FALSE(lyapac::certify::FloatingPointEnvironmentIsSound(&why));
  EXPECT_NE(why.find("denormals-are-zero"), std::string::npos) << why;
  _mm_setcsr(csr);
#endif
  EXPECT_TRUE(lyapac::certify::FloatingPointEnvironmentIsSound(&why)) << why;
}

TEST(Interval, OneThirdIsStrictlyEnclosed) {
  const Interval t = Interval(1.0) / Interval(3.0);
  Big third;
  mpfr_set_ui(third.v, 1, MPFR_RNDN);
  mpfr_div_ui(third.v, third.v, 3, MPFR_RNDN);
  EXPECT_LT(mpfr_cmp_d(third.v, t.hi), 0);
  EXPECT_GT(mpfr_cmp_d(third.v, t.lo), 0);
  EXPECT_LE(t.hi - t.lo, 4e-16);  // two ulps of 1/3
}

TEST(Interval, PointOnePlusPointTwoContainsTheExactSum) {
  const Interval s = Interval(0.1) + Interval(0.2);
  Big a(0.1), b(0.2), sum;
  mpfr_add(sum.v, a.v, b.v, MPFR_RNDN);  // exact at 200 bits
  EXPECT_TRUE(Contains(s, sum));
  EXPECT_TRUE(s.contains(0.1 + 0.2));
  EXPECT_LE(s.width(), 3e-16);
}

TEST(Interval, PiEnclosure) {
  Big pi;
  mpfr_const_pi(pi.v, MPFR_RNDN);
  EXPECT_TRUE(Contains(Interval::Pi(), pi));
  EXPECT_LT(Interval::Pi().lo, Interval::Pi().hi);
}

TEST(Interval, ArithmeticContainsMpfrResults) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-10.0, 10.0);
  for (int i = 0; i < 2000; ++i) {
    const double x = u(rng), y = u(rng);
    Big bx(x), by(y), r;
    mpfr_add(r.v, bx.v, by.v, MPFR_RNDN);
    EXPECT_TRUE(Contains(Interval(x) + Interval(y), r));
    mpfr_sub(r.v, bx.v, by.v, MPFR_RNDN);
    EXPECT_TRUE(Contains(Interval(x) - Interval(y), r));
    mpfr_mul(r.v, bx.v, by.v, MPFR_RNDN);
    EXPECT_TRUE(Contains(Interval(x) * Interval(y), r));
    mpfr_div(r.v, bx.v, by.v, MPFR_RNDN);
    EXPECT_TRUE(Contains(Interval(x) / Interval(y), r));
    mpfr_sqrt(r.v, Big(std::fabs(x)).v, MPFR_RNDN);
    EXPECT_TRUE(Contains(Sqrt(Interval(std::fabs(x))), r));
    mpfr_sqr(r.v, bx.v, MPFR_RNDN);
    EXPECT_TRUE(Contains(Sqr(Interval(x)), r));
  }
}

TEST(Interval, IntervalOperationsContainEveryPointResult) {
  const Interval a(-1.5, 2.0), b(0.5, 3.0);
  for (double x = -1.5; x <= 2.0; x += 0.125) {
    for (double y = 0.5; y <= 3.0; y += 0.125) {
      EXPECT_TRUE((a * b).contains(x * y));
      EXPECT_TRUE((a / b).contains(x / y));
      EXPECT_TRUE((a - b).contains(x - y));
    }
    EXPECT_TRUE(Sqr(a).contains(x * x));
  }
  EXPECT_EQ(Sqr(a).lo, 0.0);  // contains 0: no negative square
  EXPECT_TRUE(std::isinf((a / Interval(-1.0, 1.0)).hi));
}

TEST(Interval, SinCosAtPointsContainMpfr) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-20.0, 20.0);
  for (int i = 0; i < 5000; ++i) {
    const double x = i < 200 ? (i - 100) * std::numbers::pi / 4 : u(rng);  // also near kπ/4
    Big bx(x), s, c;
    mpfr_sin(s.v, bx.v, MPFR_RNDN);
    mpfr_cos(c.v, bx.v, MPFR_RNDN);
    const Interval is = Sin(Interval(x)), ic = Cos(Interval(x));
    EXPECT_TRUE(Contains(is, s)) << "x = " << x;
    EXPECT_TRUE(Contains(ic, c)) << "x = " << x;
    // A few ulps of x (the reduction x − k·π/2 rounds at the scale of x), not a loose bound.
    EXPECT_LE(is.width(), 2e-15 * (1.0 + std::fabs(x))) << "x = " << x;
    EXPECT_LE(ic.width(), 2e-15 * (1.0 + std::fabs(x))) << "x = " << x;
  }
}

TEST(Interval, SinCosOverIntervalsContainSampledValues) {
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> u(-8.0, 8.0), w(0.0, 2.0);
  for (int i = 0; i < 500; ++i) {
    const double lo = u(rng), hi = lo + w(rng);
    const Interval s = Sin(Interval(lo, hi)), c = Cos(Interval(lo, hi));
    for (int k = 0; k <= 64; ++k) {
      const double x = lo + (hi - lo) * k / 64.0;
      Big bx(x), bs, bc;
      mpfr_sin(bs.v, bx.v, MPFR_RNDN);
      mpfr_cos(bc.v, bx.v, MPFR_RNDN);
      EXPECT_TRUE(Contains(s, bs));
      EXPECT_TRUE(Contains(c, bc));
    }
  }
}

TEST(Interval, ExtremaAreIncluded) {
  const double h = std::numbers::pi / 2;
  // Around π/2 and 5π/2 sin reaches 1; around 3π/2 and −π/2 it reaches −1.
  EXPECT_EQ(Sin(Interval(h - 0.1, h + 0.1)).hi, 1.0);
  EXPECT_EQ(Sin(Interval(5 * h - 1e-9, 5 * h + 1e-9)).hi, 1.0);
  EXPECT_EQ(Sin(Interval(3 * h - 0.2, 3 * h + 0.1)).lo, -1.0);
  EXPECT_EQ(Sin(Interval(-h - 0.2, -h + 0.1)).lo, -1.0);
  EXPECT_EQ(Cos(Interval(-0.1, 0.1)).hi, 1.0);
  EXPECT_EQ(Cos(Interval(std::numbers::pi - 0.1, std::numbers::pi + 0.1)).lo, -1.0);
  // Monotone pieces stay tight: sin on [0.1, 0.2] is [sin 0.1, sin 0.2] up to rounding.
  const Interval s = Sin(Interval(0.1, 0.2));
  EXPECT_NEAR(s.lo, std::sin(0.1), 1e-15);
  EXPECT_NEAR(s.hi, std::sin(0.2), 1e-15);
  EXPECT_EQ(Sin(Interval(0.0, 7.0)).lo, -1.0);  // a whole period
}

TEST(Interval, WidthSanity) {
  const Interval a(1.0, 2.0);
  EXPECT_GE(a.width(), 1.0);
  EXPECT_LE(a.width(), 1.0 + 1e-15);
  Interval acc(0.0);
  for (int i = 0; i < 1000; ++i) acc += Interval(0.001);
  EXPECT_TRUE(acc.contains(1.0));
  EXPECT_LE(acc.width(), 1e-12);  // 1000 additions, one ulp each side
  EXPECT_LT(lyapac::certify::NextDown(1.0), 1.0);
  EXPECT_GT(lyapac::certify::NextUp(1.0), 1.0);
  EXPECT_GT(lyapac::certify::NextUp(0.0), 0.0);
}

}  // namespace
