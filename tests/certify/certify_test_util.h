#pragma once
// Certificate problems for the tests: filter constants made by hand with the formulas of
// controller/lyapunov_filter.h (so the tests do not need the filter's implementation) and a
// small joint box on the paper-sim trajectory.
#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "certify/certify.h"
#include "controller/lyapunov_filter.h"
#include "ur/actuator.h"

namespace lyapac::certify::testing {

// H as ur::FkSecondDerivativeBound states it: L_j = Σ_{i≥j}(|a_i| + |d_i|) + ‖tool‖,
// M_ij = L_max(i,j), H = max row sum.
inline double FilterRemainderBound(const ur::UrModel& m) {
  double L[6];
  double acc = m.T_flange_tool.topRightCorner<3, 1>().norm();
  for (int j = 5; j >= 0; --j) L[j] = acc += std::fabs(m.dh[j].a_m) + std::fabs(m.dh[j].d_m);
  double H = 0.0;
  for (int i = 0; i < 6; ++i) {
    double row = 0.0;
    for (int j = 0; j < 6; ++j) row += L[std::max(i, j)];
    H = std::max(H, row);
  }
  return H;
}

inline controller::LyapunovFilterConstants HandFilterConstants(const ur::UrModel& m, double T,
                                                               const Matrix3d& Q, double alpha,
                                                               double rho_b,
                                                               bool include_remainder = true) {
  controller::LyapunovFilterConstants k;
  k.sample_time_s = T;
  k.Q = Q;
  k.L = Q.llt().matrixL();
  Eigen::SelfAdjointEigenSolver<Matrix3d> es(Q);
  k.lambda_min_Q = es.eigenvalues()(0) * (1.0 - 1e-12);
  k.lambda_max_Q = es.eigenvalues()(2) * (1.0 + 1e-12);
  k.H_m = FilterRemainderBound(m);
  k.c = include_remainder ? 0.5 * T * T * k.H_m * std::sqrt(k.lambda_max_Q) : 0.0;
  k.alpha = alpha;
  k.ball_radius_m = rho_b;
  k.b_floor = std::sqrt(k.lambda_min_Q) * rho_b * (1.0 - 1e-6);
  k.margin_rel = 1e-9;
  k.margin_abs = 1e-13;
  k.qd_max_rad_s = m.qd_max_rad_s;
  return k;
}

// paper-sim's model, T, Q and reference with a small joint box on its trajectory (σ_min ≥ 0.3
// there) and E = 5 cm: a certificate that holds and takes well under a second.
inline CertifyProblem SmallProblem(double alpha = 1e-4, bool include_remainder = true) {
  CertifyProblem p;
  p.model = ur::MakeUr10(ur::BaseFrame::kBaseLink);
  p.filter = HandFilterConstants(p.model, 0.002, 10.0 * Matrix3d::Identity(), alpha, 5e-5,
                                 include_remainder);
  p.q_min_rad << -3.2, -1.75, 1.0, 0.6, -1.0, -3.2;
  p.q_max_rad << 3.2, -1.6, 1.2, 0.8, -0.8, 3.2;
  p.sigma_min_m = 0.1;
  p.error_max_m = 0.05;
  p.duration_s = 20.0;
  return p;
}

inline CertifyOptions SmallOptions() {
  CertifyOptions o;
  o.joints.max_depth = 30;
  o.joints.max_boxes = 200000;
  o.joints.split_depth = 3;
  o.volume_samples = 2000;  // the region's volume share, cheaply (the volume test asks for more)
  return o;
}

/// SmallProblem behind the actuator preset `actuator` with speedj's ramp modelled: the filter of
/// T = 2 ms, Q = 10 I, R = 0.1 I, ρ_b = 1e-4 m at a rate limit of 10 rad/s².
inline CertifyProblem ActuatorProblem(const char* actuator) {
  CertifyProblem p = SmallProblem();
  controller::LyapunovFilterOptions fo;
  fo.ball_radius_m = 1e-4;
  fo.actuator = ur::ActuatorPreset(actuator);
  fo.command_accel_rad_s2 = 10.0;
  p.filter = controller::LyapunovFilter(p.model, 0.002, 10.0 * Matrix3d::Identity(),
                                        0.1 * Matrix6d::Identity(), fo)
                 .constants();
  return p;
}

/// The ideal actuator (the URScript line's grid and speedj's ramp: W = 0).
inline CertifyProblem IdealActuatorProblem() { return ActuatorProblem("ideal"); }

/// ur-e-series: a latency of one period, predicted by the filter, and a noise of 1e-6 rad per
/// period (W).
inline CertifyProblem LatentActuatorProblem() { return ActuatorProblem("ur-e-series"); }

}  // namespace lyapac::certify::testing
