#pragma once
/// Discretisation check: SUNDIALS CVODE integrates the continuous-time kinematics q̇ = u,
/// ẋ = J(q) u with the controller's command held constant over one sample (zero-order hold),
/// and the Euler output model of (eq. 1), x(k+1) = x(k) + T J(k) u(k), is compared with it for
/// several T. The part of ΔL_c that the Euler model's error accounts for is reported: the
/// appendix's "assuming fine discretization, Δe_c is very small" made measurable.

#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "controller/spec.h"
#include "verify/constants.h"
#include "verify/lyapunov.h"
#include "verify/sampling.h"

namespace lyapac::verify {

struct DiscretizationOptions {
  std::vector<double> sample_times_s{0.0005, 0.001, 0.002, 0.004, 0.008};
  int states = 200;  ///< uniform samples (indices 0..states−1 of the sweep's uniform sequence)
  SamplingOptions sampling;
  LyapunovOptions lyapunov;
  double rtol = 1e-12;  ///< CVODE relative tolerance
  double atol = 1e-14;  ///< CVODE absolute tolerance [m, rad]
};

/// One row of the table (one T).
struct DiscretizationRow {
  double T = 0.0;
  int states = 0;
  double median_euler_error_m = 0, max_euler_error_m = 0;  ///< ‖x_Euler − x_CVODE‖
  double max_fk_vs_cvode_m = 0;                            ///< ‖f(q + Tu) − x_CVODE‖
  double median_dL_abs = 0;                                ///< |ΔL_c| (exact)
  double median_euler_dL_share = 0, max_euler_dL_share = 0;  ///< |‖e'_E‖² − ‖e'‖²| / |ΔL_c|
  double median_dec_sq_share = 0;  ///< ½Ξ‖Δe_c‖² / |ΔL_c|, the term the appendix drops
  double median_ec_state_change = 0;  ///< ‖e_c(k+1) − e_c(k) − Δe_c‖, the change (eq. 24) ignores
  /// log(err_T / err_T') / log(T / T') vs the previous row; NaN on the first row (JSON null).
  double order_vs_previous = std::numeric_limits<double>::quiet_NaN();
};

struct DiscretizationSummary {
  std::vector<DiscretizationRow> rows;
  double cvode_rtol = 0, cvode_atol = 0;
};

/// Runs the check. Throws std::invalid_argument on a non-positive sample time, std::runtime_error
/// if CVODE fails.
DiscretizationSummary RunDiscretizationCheck(const controller::RunSpec& run,
                                             const lyapunov::DesignConstants& constants,
                                             const DiscretizationOptions& options);
nlohmann::json ToJson(const DiscretizationSummary& s);

/// Integrates q̇ = u, ẋ = J(q)u over [0, T] from (q0, x0) with CVODE (Adams, dense Newton);
/// returns x(T).
Vector3d IntegrateZeroOrderHold(const ur::UrModel& model, const Vector6d& q0, const Vector3d& x0,
                                const Vector6d& u, double T, double rtol, double atol);

}  // namespace lyapac::verify
