#include "verify/discretization.h"

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "controller/registry.h"
#include "ur/kinematics.h"

namespace lyapac::verify {

namespace {
struct ZohData {
  const ur::UrModel* model;
  ur::Ur10Data* data;
  Vector6d u;
};

int Rhs(sunrealtype /*t*/, N_Vector y, N_Vector ydot, void* user) {
  auto* d = static_cast<ZohData*>(user);
  const sunrealtype* Y = N_VGetArrayPointer(y);
  sunrealtype* Yd = N_VGetArrayPointer(ydot);
  Vector6d q;
  for (int i = 0; i < 6; ++i) q[i] = Y[i];
  ur::ComputeKinematics(*d->model, q, d->data);
  const Vector3d xd = d->data->J_position * d->u;
  for (int i = 0; i < 6; ++i) Yd[i] = d->u[i];
  for (int i = 0; i < 3; ++i) Yd[6 + i] = xd[i];
  return 0;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + m, v.end());
  return v[m];
}
}  // namespace

Vector3d IntegrateZeroOrderHold(const ur::UrModel& model, const Vector6d& q0, const Vector3d& x0,
                                const Vector6d& u, double T, double rtol, double atol) {
  SUNContext ctx = nullptr;
  if (SUNContext_Create(nullptr, &ctx) != 0)
    throw std::runtime_error("CVODE: SUNContext_Create failed");
  ur::Ur10Data data(model);
  ZohData zd{&model, &data, u};
  N_Vector y = N_VNew_Serial(9, ctx);
  sunrealtype* Y = N_VGetArrayPointer(y);
  for (int i = 0; i < 6; ++i) Y[i] = q0[i];
  for (int i = 0; i < 3; ++i) Y[6 + i] = x0[i];
  void* mem = CVodeCreate(CV_ADAMS, ctx);
  SUNMatrix A = SUNDenseMatrix(9, 9, ctx);
  SUNLinearSolver LS = SUNLinSol_Dense(y, A, ctx);
  int flag = CVodeInit(mem, Rhs, 0.0, y);
  flag |= CVodeSStolerances(mem, rtol, atol);
  flag |= CVodeSetUserData(mem, &zd);
  flag |= CVodeSetLinearSolver(mem, LS, A);
  flag |= CVodeSetMaxNumSteps(mem, 100000);
  sunrealtype tret = 0.0;
  if (flag == 0) flag = CVode(mem, T, y, &tret, CV_NORMAL);
  Vector3d x(Y[6], Y[7], Y[8]);
  CVodeFree(&mem);
  SUNLinSolFree(LS);
  SUNMatDestroy(A);
  N_VDestroy(y);
  SUNContext_Free(&ctx);
  if (flag < 0) throw std::runtime_error("CVODE failed with flag " + std::to_string(flag));
  return x;
}

namespace {

// The per-state samples of one sample time.
struct StateSamples {
  std::vector<double> err, share, dl, decsq, ecs;
};

// The design constants at sample time T: K_J and Γ_min change with T; Γ is kept (the analysis'
// choice).
lyapunov::DesignConstants ConstantsAtSampleTime(const lyapunov::DesignConstants& c0, double T) {
  lyapunov::DesignConstants c = c0;
  c.sample_time_s = T;
  c.K_J = T * T * c.lambda_J * c.norm_R_inv;
  c.gamma_min = lyapunov::GammaMin(c.norm_Q, c.K_J, c.lambda_J);
  lyapunov::ComputeUubRadii(&c);
  return c;
}

// One state's Euler, FK and CVODE steps compared; false if ΔL_c could not be evaluated.
bool SampleState(const controller::RunSpec& sc, const StateSpace& space,
                 const lyapunov::DesignConstants& c, const DiscretizationOptions& o, int i,
                 LyapunovEvaluator* ev, ur::Ur10Data* data, DiscretizationRow* row,
                 StateSamples* out) {
  const double T = sc.common.sample_time_s;
  VerifyState st;
  LyapunovResult r;
  DrawState(space, o.sampling, SamplerKind::kUniform, static_cast<std::uint64_t>(i), &st);
  ev->Evaluate(st, &r);
  if (!r.ok) return false;
  ur::ComputeKinematics(sc.model, st.q, data);
  const Vector3d x = data->p_BE;
  const Vector3d x_euler = x + T * data->J_position * r.u;
  const Vector6d q1 = st.q + T * r.u;
  ur::ComputeForwardKinematics(sc.model, q1, data);
  const Vector3d x_fk = data->p_BE;
  const Vector3d x_cv = IntegrateZeroOrderHold(sc.model, st.q, x, r.u, T, o.rtol, o.atol);
  const Vector3d xd1 = x + r.e + r.G;
  const double d = std::abs((xd1 - x_euler).squaredNorm() - (xd1 - x_cv).squaredNorm());
  out->err.push_back((x_euler - x_cv).norm());
  row->max_fk_vs_cvode_m = std::max(row->max_fk_vs_cvode_m, (x_fk - x_cv).norm());
  const double adl = std::max(std::abs(r.dL), 1e-300);
  out->dl.push_back(std::abs(r.dL));
  out->share.push_back(d / adl);
  out->decsq.push_back(0.5 * c.xi * r.delta_ec_realized.squaredNorm() / adl);
  out->ecs.push_back((r.e_c_next - r.e_c - r.delta_ec_realized).norm());
  return true;
}

// The row's medians and maxima.
void FinishRow(const StateSamples& t, DiscretizationRow* row) {
  row->median_euler_error_m = Median(t.err);
  row->max_euler_error_m = t.err.empty() ? 0.0 : *std::max_element(t.err.begin(), t.err.end());
  row->median_dL_abs = Median(t.dl);
  row->median_euler_dL_share = Median(t.share);
  row->max_euler_dL_share =
      t.share.empty() ? 0.0 : *std::max_element(t.share.begin(), t.share.end());
  row->median_dec_sq_share = Median(t.decsq);
  row->median_ec_state_change = Median(t.ecs);
}

}  // namespace

DiscretizationSummary RunDiscretizationCheck(const controller::RunSpec& sc0,
                                             const lyapunov::DesignConstants& c0,
                                             const DiscretizationOptions& o) {
  DiscretizationSummary out;
  out.cvode_rtol = o.rtol;
  out.cvode_atol = o.atol;
  double prev_T = 0.0, prev_err = 0.0;
  const StateSpace space = StateSpaceOf(sc0, o.lyapunov.controller);
  for (double T : o.sample_times_s) {
    if (!(T > 0.0))
      throw std::invalid_argument("sample_times_s: expected values > 0, got " + std::to_string(T));
    controller::RunSpec sc = sc0;  // the same run at this sample time
    sc.common.sample_time_s = T;
    const lyapunov::DesignConstants c = ConstantsAtSampleTime(c0, T);
    LyapunovEvaluator ev(sc, c, o.lyapunov);
    ur::Ur10Data data(sc.model);
    DiscretizationRow row;
    row.T = T;
    StateSamples samples;
    for (int i = 0; i < o.states; ++i) {
      if (SampleState(sc, space, c, o, i, &ev, &data, &row, &samples)) ++row.states;
    }
    FinishRow(samples, &row);
    if (prev_T > 0.0 && prev_err > 0.0 && row.median_euler_error_m > 0.0) {
      row.order_vs_previous = std::log(row.median_euler_error_m / prev_err) / std::log(T / prev_T);
    }
    prev_T = T;
    prev_err = row.median_euler_error_m;
    out.rows.push_back(row);
  }
  return out;
}

nlohmann::json ToJson(const DiscretizationSummary& s) {
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& r : s.rows) {
    rows.push_back({{"T_s", r.T},
                    {"states", r.states},
                    {"median_euler_error_m", r.median_euler_error_m},
                    {"max_euler_error_m", r.max_euler_error_m},
                    {"max_fk_vs_cvode_m", r.max_fk_vs_cvode_m},
                    {"median_abs_dL", r.median_dL_abs},
                    {"median_euler_share_of_dL", r.median_euler_dL_share},
                    {"max_euler_share_of_dL", r.max_euler_dL_share},
                    {"median_dropped_dec_sq_share_of_dL", r.median_dec_sq_share},
                    {"median_ec_state_change", r.median_ec_state_change},
                    {"observed_order", r.order_vs_previous}});
  }
  return {{"cvode",
           {{"method", "Adams, dense Newton"}, {"rtol", s.cvode_rtol}, {"atol", s.cvode_atol}}},
          {"rows", rows}};
}

}  // namespace lyapac::verify
