// certify/interval_barrier.h: the enclosures of h, ∇h and D²h hold the float values
// (ur::BarrierMeasure, central differences of its gradient) at random points of random boxes
// (widths 1e-4 … 0.3), are tight on point boxes and narrow linearly with the box; the Hessian
// norm bound holds.
#include "certify/interval_barrier.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <random>
#include <vector>

#include "ur/barrier_measure.h"
#include "ur/kinematics.h"
#include "ur/model.h"

namespace {

using namespace lyapac;
using certify::Interval;
using certify::IntervalBarrier;
using certify::JointBox;

std::vector<ur::UrModel> Models() {
  ur::UrModel tool = ur::MakeUr10(ur::BaseFrame::kBaseLink);
  tool.T_flange_tool.topRightCorner<3, 1>() = Vector3d(0.05, -0.02, 0.15);
  return {ur::MakeUr10(), ur::MakeUr10e(ur::BaseFrame::kBaseLink), tool};
}

double H(const ur::UrModel& m, const Vector6d& q, Vector6d* grad) {
  ur::Ur10Data d(m);
  ur::ComputeKinematics(m, q, &d);
  return ur::BarrierMeasure(d, grad);
}

// D²h by central differences of the analytic gradient (step 1e-6: error ~1e-10 in these units).
Matrix6d HessianFd(const ur::UrModel& m, const Vector6d& q) {
  Matrix6d Hm;
  for (int i = 0; i < 6; ++i) {
    Vector6d dq = Vector6d::Zero(), gp, gm;
    dq[i] = 1e-6;
    H(m, q + dq, &gp);
    H(m, q - dq, &gm);
    Hm.col(i) = (gp - gm) / 2e-6;
  }
  return 0.5 * (Hm + Hm.transpose());
}

// A box of the given width around a configuration with h ≥ 0.003 (away from the singularities).
JointBox BoxAround(const ur::UrModel& m, std::mt19937_64* rng, double width, Vector6d* centre) {
  std::uniform_real_distribution<double> u(-2.5, 2.5);
  for (;;) {
    for (int i = 0; i < 6; ++i) (*centre)[i] = u(*rng);
    if (H(m, *centre, nullptr) >= 0.003) break;
  }
  JointBox b;
  for (int i = 0; i < 6; ++i)
    b[i] = Interval((*centre)[i] - 0.5 * width, (*centre)[i] + 0.5 * width);
  return b;
}

bool In(const Interval& i, double x, double tol) { return i.lo - tol <= x && x <= i.hi + tol; }

TEST(IntervalBarrier, EnclosesHItsGradientAndHessianAtRandomPointsOfRandomBoxes) {
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int boxes = 0, undefined = 0;
  for (const ur::UrModel& m : Models()) {
    for (const double width : {1e-4, 1e-3, 1e-2, 0.05, 0.3}) {
      for (int n = 0; n < 10; ++n) {
        Vector6d c;
        const JointBox box = BoxAround(m, &rng, width, &c);
        const IntervalBarrier b = certify::ComputeIntervalBarrier(m, box);
        ++boxes;
        if (!b.defined) {
          ++undefined;  // e₂'s enclosure reaches 0: allowed only for wide boxes
          EXPECT_GE(width, 0.05);
          continue;
        }
        const double K = certify::HessianNormBound(b);
        for (int s = 0; s < 10; ++s) {
          Vector6d q, g;
          for (int i = 0; i < 6; ++i) q[i] = box[i].lo + u(rng) * (box[i].hi - box[i].lo);
          const double h = H(m, q, &g);
          // The float h and ∇h carry their own rounding (≲ 1e-15 relative); D²h by differences
          // about 1e-9 absolute.
          EXPECT_TRUE(In(b.h, h, 1e-14)) << b.h.ToString() << " vs " << h;
          for (int i = 0; i < 6; ++i) EXPECT_TRUE(In(b.grad[i], g[i], 1e-13)) << i;
          const Matrix6d Hfd = HessianFd(m, q);
          for (int i = 0; i < 6; ++i) {
            for (int j = 0; j <= i; ++j) {
              EXPECT_TRUE(In(b.H(i, j), Hfd(i, j), 1e-7))
                  << "(" << i << ", " << j << "): " << b.H(i, j).ToString() << " vs " << Hfd(i, j);
            }
          }
          const double norm =
              Eigen::SelfAdjointEigenSolver<Matrix6d>(Hfd).eigenvalues().cwiseAbs().maxCoeff();
          EXPECT_LE(norm, K + 1e-7);
        }
      }
    }
  }
  EXPECT_EQ(boxes, 150);
  EXPECT_EQ(undefined, 0) << "e₂ by Cauchy–Binet stays positive on these boxes";
}

// On a point box the enclosures are the float values to rounding: h to 1e-12 of h, ∇h to 1e-11 of
// ‖∇h‖∞ + h (entries near 0 cannot be relatively tight; ∇h's jets take a few thousand operations,
// each one ulp wider, and the widths measured were up to 2.3e-12 of it).
TEST(IntervalBarrier, IsTightOnPointBoxes) {
  std::mt19937_64 rng(29);
  for (const ur::UrModel& m : Models()) {
    for (int n = 0; n < 50; ++n) {
      Vector6d c, g;
      const JointBox box = BoxAround(m, &rng, 0.0, &c);
      const IntervalBarrier b = certify::ComputeIntervalBarrier(m, box);
      ASSERT_TRUE(b.defined);
      const double h = H(m, c, &g);
      EXPECT_LE(b.h.hi - b.h.lo, 1e-12 * h) << b.h.ToString();
      EXPECT_TRUE(In(b.h, h, 1e-14));
      for (int i = 0; i < 6; ++i) {
        EXPECT_LE(b.grad[i].hi - b.grad[i].lo, 1e-11 * (g.cwiseAbs().maxCoeff() + h)) << i;
      }
    }
  }
}

// The enclosure's width is of the order of the box's: a box 10× narrower gives an h enclosure
// between 5× and 20× narrower (at widths 1e-3 and 1e-4, where the first-order term dominates).
TEST(IntervalBarrier, NarrowsLinearlyWithTheBox) {
  std::mt19937_64 rng(31);
  const ur::UrModel m = ur::MakeUr10();
  for (int n = 0; n < 20; ++n) {
    Vector6d c;
    const JointBox wide = BoxAround(m, &rng, 1e-3, &c);
    JointBox narrow;
    for (int i = 0; i < 6; ++i) narrow[i] = Interval(c[i] - 0.5e-4, c[i] + 0.5e-4);
    const IntervalBarrier bw = certify::ComputeIntervalBarrier(m, wide);
    const IntervalBarrier bn = certify::ComputeIntervalBarrier(m, narrow);
    ASSERT_TRUE(bw.defined && bn.defined);
    const double ratio = (bw.h.hi - bw.h.lo) / (bn.h.hi - bn.h.lo);
    EXPECT_GT(ratio, 5.0) << n;
    EXPECT_LT(ratio, 20.0) << n;
  }
}

}  // namespace
