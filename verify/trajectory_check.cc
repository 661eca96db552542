#include "verify/trajectory_check.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <stdexcept>

#include "controller/registry.h"
#include "controller/simulation.h"

namespace lyapac::verify {

namespace {

// One step of the closed-loop run, as the controller computed it.
struct Raw {
  Vector3d e, x_d;
  Vector6d q, e_c, lambda_hat, u;
  double psi, ue_norm, J_norm, D_norm, gmg;
};

// Counts over the evaluated steps.
struct Tally {
  std::int64_t dec = 0, holds = 0, outside = 0, out_dec = 0, evaluated = 0;
  double sum_sq_last = 0.0;
  int count_last = 0;
};

std::vector<Raw> SimulateRun(const controller::RunSpec& sc, controller::KinematicController* ctl);
TrajectoryStep StartRow(const Raw& raw, int k, int n, double T, const lyapunov::DesignConstants& c,
                        TrajectoryCheckSummary* s, Tally* tally);
bool StepDeltaJ(const TrajectoryCheckOptions& o, const std::vector<Raw>& raw, int k, double T,
                const GroundTruthCostToGo* gt, TrajectoryCheckSummary* s, double* dJ);
void EvaluateStep(const Raw& a, const Raw& b, double dJ, const lyapunov::DesignConstants& c,
                  TrajectoryStep* row, TrajectoryCheckSummary* s, Tally* tally);
void FinishSummary(const Tally& tally, const lyapunov::DesignConstants& c,
                   TrajectoryCheckSummary* s);

}  // namespace

TrajectoryCheckSummary RunTrajectoryCheck(const controller::RunSpec& sc0,
                                          const lyapunov::DesignConstants& c,
                                          const TrajectoryCheckOptions& o) {
  std::string why;
  if (!o.lyapunov.IsValid(&why)) throw std::invalid_argument(why);
  const bool ground_truth = o.lyapunov.cost_to_go == lyapunov::CostToGo::kGroundTruth;
  if (ground_truth && o.ground_truth_stride < 1) {
    throw std::invalid_argument("ground_truth_stride: expected >= 1, got " +
                                std::to_string(o.ground_truth_stride));
  }
  controller::RunSpec sc = sc0;
  if (o.duration_s > 0.0) sc.duration_s = o.duration_s;
  auto ctl = controller::MakeController(sc, o.controller);
  if (!ctl->learns()) {
    throw std::invalid_argument(
        "trajectory controller: expected an actor-critic controller, got '" + o.controller + "'");
  }
  const double T = sc.common.sample_time_s;
  const std::vector<Raw> raw = SimulateRun(sc, ctl.get());
  const int n = static_cast<int>(raw.size());
  TrajectoryCheckSummary s;
  std::unique_ptr<GroundTruthCostToGo> gt;
  if (ground_truth) {
    gt = std::make_unique<GroundTruthCostToGo>(sc, o.lyapunov.horizon_steps,
                                               o.lyapunov.ground_truth_tol, 0.0,
                                               o.lyapunov.ground_truth_starts);
    s.ground_truth_stride = o.ground_truth_stride;
  }
  s.controller = o.controller;
  s.cost_to_go = std::string(ToString(o.lyapunov.cost_to_go));
  s.steps = n;
  s.r_e = c.r_e;
  Tally tally;
  s.min_e_norm = std::numeric_limits<double>::infinity();
  for (int k = 0; k < n; ++k) {
    TrajectoryStep row = StartRow(raw[k], k, n, T, c, &s, &tally);
    double dJ = 0.0;
    if (StepDeltaJ(o, raw, k, T, gt.get(), &s, &dJ)) {
      EvaluateStep(raw[k], raw[k + 1], dJ, c, &row, &s, &tally);
    }
    s.rows.push_back(row);
  }
  FinishSummary(tally, c, &s);
  return s;
}

namespace {

// Runs the controller from q0 until the run's end or a failed step.
std::vector<Raw> SimulateRun(const controller::RunSpec& sc, controller::KinematicController* ctl) {
  const auto ref = controller::MakeTrajectory(sc.reference);
  const double T = sc.common.sample_time_s;
  const int K = controller::NumSteps(sc.duration_s, T);
  const Matrix6d R_inv = sc.common.R.inverse();
  std::vector<Raw> raw;
  raw.reserve(K);
  Vector6d q = sc.q0;
  controller::StepOutput out;
  for (int k = 0; k < K; ++k) {
    if (ctl->Step(k, q, ref->Position(k * T), ref->Position((k + 1) * T), &out) !=
        controller::StepStatus::kOk) {
      break;
    }
    Raw r;
    r.e = out.e;
    r.x_d = ref->Position(k * T);
    r.q = q;
    r.e_c = out.e_c;
    r.lambda_hat = out.lambda_hat;
    r.u = out.u;
    r.psi = out.psi;
    r.ue_norm = (out.u_d - out.u).norm();
    r.J_norm = lyapunov::SpectralNorm36(out.J);
    r.D_norm = lyapunov::SpectralNorm36(T * T * out.J * R_inv);
    r.gmg = (out.G - T * out.J * out.u_d).norm();
    raw.push_back(r);
    q += T * out.u;
  }
  return raw;
}

// The first part of a step's row: norms, the UUB ball, Assumption 1 and the last 20 %.
TrajectoryStep StartRow(const Raw& raw, int k, int n, double T, const lyapunov::DesignConstants& c,
                        TrajectoryCheckSummary* s, Tally* tally) {
  TrajectoryStep row;
  row.t = k * T;
  row.e_norm = raw.e.norm();
  row.ue_norm = raw.ue_norm;
  row.J_norm = raw.J_norm;
  row.ec_norm = raw.e_c.norm();
  row.G_minus_Gd_norm = raw.gmg;
  row.in_uub_ball = row.e_norm <= c.r_e;
  row.dL = row.bound21 = std::numeric_limits<double>::quiet_NaN();
  s->max_J_norm = std::max(s->max_J_norm, row.J_norm);
  s->min_e_norm = std::min(s->min_e_norm, row.e_norm);
  if (k >= n - n / 5) {
    tally->sum_sq_last += row.e_norm * row.e_norm;
    ++tally->count_last;
  }
  return row;
}

// ΔJ of step k by the options' estimate; false where it has none (past the run's end, off
// the ground-truth stride, or a failed ground-truth solve, counted in s->failed_steps).
bool StepDeltaJ(const TrajectoryCheckOptions& o, const std::vector<Raw>& raw, int k, double T,
                const GroundTruthCostToGo* gt, TrajectoryCheckSummary* s, double* dJ) {
  const int n = static_cast<int>(raw.size());
  const int N = o.lyapunov.horizon_steps;
  bool have = k + 1 < n;
  *dJ = 0.0;
  if (o.lyapunov.cost_to_go == lyapunov::CostToGo::kRollout) {
    have = k + N < n;  // J_N(k+1) needs ψ up to k + N
    if (have) *dJ = raw[k + N].psi - raw[k].psi;
  } else if (o.lyapunov.cost_to_go == lyapunov::CostToGo::kBellman) {
    *dJ = -raw[k].psi;
  } else if (gt) {
    have = have && k % o.ground_truth_stride == 0;
    if (have) {
      // The run's own x_d(k) and q(k+1): the shifted reference of the state is the
      // scenario's reference itself (t_ref = kT).
      GroundTruthCostToGo::Result g;
      have = gt->Compute(raw[k].q, raw[k].x_d, k * T, raw[k + 1].q, raw[k].u, &g);
      if (have) {
        *dJ = g.J_k1 - g.J_k;
      } else {
        ++s->failed_steps;
      }
    }
  } else if (have) {
    *dJ = 0.5 * (raw[k].lambda_hat + raw[k + 1].lambda_hat).dot(T * raw[k].u);
  }
  return have;
}

// ΔL_c (eq. 18) and the bound (eq. 21) of the step from a to b, compared and counted.
void EvaluateStep(const Raw& a, const Raw& b, double dJ, const lyapunov::DesignConstants& c,
                  TrajectoryStep* row, TrajectoryCheckSummary* s, Tally* tally) {
  row->dL = (b.e - a.e).dot(b.e + a.e) + 0.5 * c.xi * (b.e_c - a.e_c).dot(b.e_c + a.e_c) +
            2.0 * c.gamma * dJ;
  row->bound21 = lyapunov::Bound21(c, row->e_norm, row->ue_norm, row->J_norm, a.D_norm);
  const double scale = a.e.squaredNorm() + b.e.squaredNorm() +
                       0.5 * c.xi * (a.e_c.squaredNorm() + b.e_c.squaredNorm()) +
                       2.0 * c.gamma * std::abs(dJ) + std::abs(row->bound21);
  const double tol = lyapunov::ComparisonTolerance(scale);
  ++tally->evaluated;
  tally->dec += row->dL < -tol;
  tally->holds += row->dL - row->bound21 <= tol;
  const bool out_uub = row->e_norm > c.r_e || row->ue_norm > c.r_ue;
  tally->outside += out_uub;
  if (out_uub) tally->out_dec += row->dL < -tol;
  if (row->dL - row->bound21 > s->worst_margin) {
    s->worst_margin = row->dL - row->bound21;
    s->worst_margin_t = row->t;
  }
}

// Fractions, Assumption 1, the final and RMS errors, and entry into the UUB ball.
void FinishSummary(const Tally& tally, const lyapunov::DesignConstants& c,
                   TrajectoryCheckSummary* s) {
  const int n = s->steps;
  s->evaluated_steps = static_cast<int>(tally.evaluated);
  s->decreasing = WilsonFraction(tally.dec, tally.evaluated);
  s->bound_holds = WilsonFraction(tally.holds, tally.evaluated);
  s->decreasing_outside_uub = WilsonFraction(tally.out_dec, tally.outside);
  s->assumption1_holds = s->max_J_norm <= c.lambda_J * (1.0 + 1e-12);
  s->final_e_norm = n ? s->rows.back().e_norm : 0.0;
  s->rms_e_last20 = tally.count_last ? std::sqrt(tally.sum_sq_last / tally.count_last) : 0.0;
  for (int k = 0; k < n; ++k) {
    if (s->rows[k].in_uub_ball) {
      s->first_entry_s = s->rows[k].t;
      break;
    }
  }
  if (n > 0 && s->rows.back().in_uub_ball) {
    int k = n - 1;
    while (k > 0 && s->rows[k - 1].in_uub_ball) --k;
    s->entered_and_stayed_s = s->rows[k].t;
  }
}

}  // namespace

nlohmann::json ToJson(const TrajectoryCheckSummary& s) {
  nlohmann::json j{{"controller", s.controller},
                   {"cost_to_go", s.cost_to_go},
                   {"steps", s.steps},
                   {"evaluated_steps", s.evaluated_steps},
                   {"failed_steps", s.failed_steps},
                   {"ground_truth_stride", s.ground_truth_stride},
                   {"dL_negative", ToJson(s.decreasing)},
                   {"bound21_holds", ToJson(s.bound_holds)},
                   {"dL_negative_outside_uub", ToJson(s.decreasing_outside_uub)},
                   {"worst_margin", s.worst_margin},
                   {"worst_margin_t_s", s.worst_margin_t},
                   {"max_J_norm", s.max_J_norm},
                   {"assumption1_holds", s.assumption1_holds},
                   {"r_e_m", s.r_e},
                   {"min_e_norm_m", s.min_e_norm},
                   {"final_e_norm_m", s.final_e_norm},
                   {"rms_e_last20_m", s.rms_e_last20}};
  j["first_entry_uub_s"] = s.first_entry_s ? nlohmann::json(*s.first_entry_s) : nlohmann::json();
  j["entered_and_stayed_uub_s"] =
      s.entered_and_stayed_s ? nlohmann::json(*s.entered_and_stayed_s) : nlohmann::json();
  return j;
}

std::string TrajectoryCsv(const TrajectoryCheckSummary& s) {
  std::string out = "t,e_norm,ue_norm,J_norm,ec_norm,G_minus_Gd_norm,dL,bound21,in_uub_ball\n";
  char buf[512];
  for (const TrajectoryStep& r : s.rows) {
    std::snprintf(buf, sizeof buf, "%.6f,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%d\n", r.t,
                  r.e_norm, r.ue_norm, r.J_norm, r.ec_norm, r.G_minus_Gd_norm, r.dL, r.bound21,
                  r.in_uub_ball ? 1 : 0);
    out += buf;
  }
  return out;
}

}  // namespace lyapac::verify
