#include "verify/falsify.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <nlopt.hpp>
#include <sstream>
#include <stdexcept>

#include "controller/registry.h"

namespace lyapac::verify {

std::string_view ToString(FalsifyObjective o) {
  switch (o) {
    case FalsifyObjective::kBoundViolation:
      return "dL_minus_bound21";
    case FalsifyObjective::kIncreaseOutsideUub:
      return "dL_outside_uub";
  }
  return "unknown";
}

bool FalsifyOptions::IsValid(std::string* why) const {
  if (starts < 0 || local_max_evaluations < 1 || global_max_evaluations < 0) {
    if (why) *why = "falsify: expected starts >= 0, local_max_evaluations >= 1, global >= 0";
    return false;
  }
  return true;
}

namespace {

constexpr double kInsidePenalty = 1e6;  // objective drop for states inside the UUB set

double ObjectiveValue(FalsifyObjective obj, const LyapunovResult& r) {
  if (!r.ok) return -1e300;
  if (obj == FalsifyObjective::kBoundViolation) return r.margin;
  return r.outside_uub ? r.dL : r.dL - kInsidePenalty;
}

bool Violates(FalsifyObjective obj, const LyapunovResult& r) {
  if (!r.ok) return false;
  if (obj == FalsifyObjective::kBoundViolation) return !r.bound_holds;
  return r.outside_uub && !r.decreasing;
}

struct Problem {
  LyapunovEvaluator* ev = nullptr;
  FalsifyObjective obj = FalsifyObjective::kBoundViolation;
  VerifyState base;
  double radius = 0.0, tmax = 0.0;
  int evaluations = 0;
  double best = -1e301;
  VerifyState best_state;
  LyapunovResult best_result;
  LyapunovResult scratch;
};

Problem MakeProblem(LyapunovEvaluator* ev, FalsifyObjective obj, const VerifyState& base,
                    double radius, double tmax) {
  Problem p;
  p.ev = ev;
  p.obj = obj;
  p.base = base;
  p.radius = radius;
  p.tmax = tmax;
  return p;
}

void Decode(const double* x, const Problem& p, VerifyState* s) {
  *s = p.base;
  for (int i = 0; i < 6; ++i) s->q[i] = x[i];
  Vector3d e(x[6], x[7], x[8]);
  const double n = e.norm();
  if (n > p.radius && n > 0.0) e *= p.radius / n;  // project onto the error ball
  s->e = e;
  s->t_ref_s = std::clamp(x[9], 0.0, p.tmax);
}

double NloptObjective(unsigned /*n*/, const double* x, double* /*grad*/, void* data) {
  auto* p = static_cast<Problem*>(data);
  VerifyState s;
  Decode(x, *p, &s);
  p->ev->Evaluate(s, &p->scratch);
  ++p->evaluations;
  const double v = ObjectiveValue(p->obj, p->scratch);
  if (v > p->best) {
    p->best = v;
    p->best_state = s;
    p->best_result = p->scratch;
  }
  return std::isfinite(v) ? v : -1e300;
}

std::vector<double> Encode(const VerifyState& s) {
  return {s.q[0], s.q[1], s.q[2], s.q[3], s.q[4], s.q[5], s.e[0], s.e[1], s.e[2], s.t_ref_s};
}

void Bounds(const controller::RunSpec& sc, double radius, double tmax, std::vector<double>* lb,
            std::vector<double>* ub) {
  lb->assign(10, 0.0);
  ub->assign(10, 0.0);
  for (int i = 0; i < 6; ++i) {
    (*lb)[i] = sc.model.q_min_rad[i];
    (*ub)[i] = sc.model.q_max_rad[i];
  }
  for (int i = 6; i < 9; ++i) {
    (*lb)[i] = -radius;
    (*ub)[i] = radius;
  }
  (*lb)[9] = 0.0;
  (*ub)[9] = tmax;
}

void RunSearch(nlopt::algorithm alg, const std::vector<double>& lb, const std::vector<double>& ub,
               int max_eval, std::vector<double> x, Problem* p) {
  nlopt::opt opt(alg, 10);
  opt.set_lower_bounds(lb);
  opt.set_upper_bounds(ub);
  opt.set_max_objective(NloptObjective, p);
  opt.set_maxeval(max_eval);
  for (int i = 0; i < 10; ++i) x[i] = std::clamp(x[i], lb[i], ub[i]);
  double f = 0.0;
  try {
    opt.optimize(x, f);
  } catch (const std::exception&) {
    // Roundoff-limited or forced stops: the best point is tracked in *p.
  }
}

// What every search of one Falsify call shares.
struct SearchContext {
  const StateSpace sc;
  const SweepOptions& sweep;
  const FalsifyOptions& o;
  LyapunovEvaluator* ev;
  double radius, tmax;
  std::vector<double> lb, ub;
};

// Worst records by this objective, at most max(1, starts) (ties: lower global index first).
std::vector<const SampleRecord*> WorstRecords(const std::vector<SampleRecord>& records,
                                              FalsifyObjective obj, int starts) {
  std::vector<const SampleRecord*> order;
  for (const SampleRecord& r : records) {
    if (r.ok && (obj == FalsifyObjective::kBoundViolation || r.outside_uub)) order.push_back(&r);
  }
  auto key = [obj](const SampleRecord* r) {
    return obj == FalsifyObjective::kBoundViolation ? r->margin : r->dL;
  };
  const size_t k = std::min<size_t>(order.size(), static_cast<size_t>(std::max(1, starts)));
  std::partial_sort(order.begin(), order.begin() + k, order.end(),
                    [&](const SampleRecord* a, const SampleRecord* b) {
                      if (key(a) != key(b)) return key(a) > key(b);
                      return a->global_index < b->global_index;
                    });
  order.resize(k);
  return order;
}

// The worst sample itself, re-evaluated.
Counterexample WorstSample(const SearchContext& x, FalsifyObjective obj, const SampleRecord& rec) {
  Counterexample ce;
  ce.objective = obj;
  ce.method = "sample";
  ce.start_global_index = rec.global_index;
  StateOfRecord(x.sc, x.sweep, rec, &ce.state);
  x.ev->Evaluate(ce.state, &ce.result);
  ce.value = ObjectiveValue(obj, ce.result);
  ce.violates = Violates(obj, ce.result);
  ce.evaluations = 1;
  return ce;
}

// The best of the local searches from the worst samples; value -1e301 if none ran.
Counterexample LocalSearches(const SearchContext& x, FalsifyObjective obj,
                             const std::vector<const SampleRecord*>& order, int* evaluations) {
  Counterexample local_best;
  local_best.value = -1e301;
  for (size_t i = 0; i < order.size() && static_cast<int>(i) < x.o.starts; ++i) {
    Problem p = MakeProblem(x.ev, obj, VerifyState(), x.radius, x.tmax);
    StateOfRecord(x.sc, x.sweep, *order[i], &p.base);
    RunSearch(nlopt::LN_BOBYQA, x.lb, x.ub, x.o.local_max_evaluations, Encode(p.base), &p);
    *evaluations += p.evaluations;
    if (p.best > local_best.value) {
      local_best.objective = obj;
      local_best.method = "local:LN_BOBYQA";
      local_best.start_global_index = order[i]->global_index;
      local_best.value = p.best;
      local_best.state = p.best_state;
      local_best.result = p.best_result;
      local_best.violates = Violates(obj, p.best_result);
      local_best.evaluations = p.evaluations;
    }
  }
  return local_best;
}

// The global search from the worst sample, polished locally.
Counterexample GlobalSearch(const SearchContext& x, FalsifyObjective obj, const SampleRecord& worst,
                            int* evaluations) {
  Problem p = MakeProblem(x.ev, obj, VerifyState(), x.radius, x.tmax);
  StateOfRecord(x.sc, x.sweep, worst, &p.base);
  RunSearch(nlopt::GN_CRS2_LM, x.lb, x.ub, x.o.global_max_evaluations, Encode(p.base), &p);
  // Polish the global optimum locally.
  Problem pl = MakeProblem(x.ev, obj, p.best_state, x.radius, x.tmax);
  RunSearch(nlopt::LN_BOBYQA, x.lb, x.ub, x.o.local_max_evaluations, Encode(p.best_state), &pl);
  *evaluations += p.evaluations + pl.evaluations;
  Counterexample ce;
  ce.objective = obj;
  ce.method = "global:GN_CRS2_LM+LN_BOBYQA";
  ce.start_global_index = worst.global_index;
  const bool polished = pl.best > p.best;
  ce.value = polished ? pl.best : p.best;
  ce.state = polished ? pl.best_state : p.best_state;
  ce.result = polished ? pl.best_result : p.best_result;
  ce.violates = Violates(obj, ce.result);
  ce.evaluations = p.evaluations + pl.evaluations;
  return ce;
}

}  // namespace

FalsifySummary Falsify(const controller::RunSpec& sc, const lyapunov::DesignConstants& c,
                       const SweepOptions& sweep, const std::vector<SampleRecord>& records,
                       const FalsifyOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) throw std::invalid_argument(why);
  const auto t0 = std::chrono::steady_clock::now();
  FalsifySummary out;
  LyapunovEvaluator ev(sc, c, sweep.lyapunov);
  const double radius = sweep.sampling.error_radius_m;
  const double tmax = sweep.sampling.t_ref_max_s > 0.0 ? sweep.sampling.t_ref_max_s : sc.duration_s;
  SearchContext x{StateSpaceOf(sc, sweep.lyapunov.controller), sweep, o, &ev, radius, tmax, {}, {}};
  Bounds(sc, radius, tmax, &x.lb, &x.ub);
  nlopt::srand(o.seed);
  for (FalsifyObjective obj :
       {FalsifyObjective::kBoundViolation, FalsifyObjective::kIncreaseOutsideUub}) {
    const std::vector<const SampleRecord*> order = WorstRecords(records, obj, o.starts);
    std::vector<Counterexample> found;
    if (!order.empty()) found.push_back(WorstSample(x, obj, *order[0]));
    Counterexample local_best = LocalSearches(x, obj, order, &out.evaluations);
    if (local_best.value > -1e301) found.push_back(local_best);
    if (o.global_max_evaluations > 0 && !order.empty()) {
      found.push_back(GlobalSearch(x, obj, *order[0], &out.evaluations));
    }
    std::stable_sort(
        found.begin(), found.end(),
        [](const Counterexample& a, const Counterexample& b) { return a.value > b.value; });
    for (auto& f : found) out.best.push_back(std::move(f));
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

nlohmann::json CounterexampleJson(const Counterexample& c, const std::string& scenario_path,
                                  const std::vector<std::string>& overrides,
                                  const lyapunov::DesignConstants& constants,
                                  const LyapunovOptions& lyapunov) {
  nlohmann::json j;
  j["kind"] = "lyapac-verify-state";
  j["scenario_path"] = scenario_path;
  j["overrides"] = overrides;
  j["lyapunov"] = {{"cost_to_go", std::string(ToString(lyapunov.cost_to_go))},
                   {"horizon_steps", lyapunov.horizon_steps},
                   {"ground_truth_tol", lyapunov.ground_truth_tol}};
  if (lyapunov.controller != "ac") j["lyapunov"]["controller"] = lyapunov.controller;
  j["constants"] = ToJson(constants);
  j["state"] = ToJson(c.state);
  j["found"] = {{"objective", std::string(ToString(c.objective))},
                {"method", c.method},
                {"start_global_index", c.start_global_index},
                {"value", c.value},
                {"violates", c.violates},
                {"dL", c.result.dL},
                {"bound21", c.result.bound21},
                {"margin", c.result.margin},
                {"outside_uub", c.result.outside_uub},
                {"e_norm_m", c.result.e_norm},
                {"ue_norm_rad_s", c.result.ue_norm}};
  return j;
}

CounterexampleSource CounterexampleSourceOf(const nlohmann::json& j) {
  for (const char* k : {"scenario_path", "lyapunov", "constants", "state"}) {
    if (!j.contains(k)) throw std::invalid_argument(std::string("state file: '") + k + "' missing");
  }
  CounterexampleSource s;
  s.scenario_path = j["scenario_path"].get<std::string>();
  s.overrides = j.value("overrides", std::vector<std::string>{});
  return s;
}

Replay ReplayCounterexample(const nlohmann::json& j, const controller::RunSpec& sc) {
  Replay r;
  r.scenario_path = CounterexampleSourceOf(j).scenario_path;
  LyapunovOptions lo;
  lo.cost_to_go =
      lyapunov::CostToGoFromString(j["lyapunov"].value("cost_to_go", std::string("rollout")));
  lo.horizon_steps = j["lyapunov"].value("horizon_steps", 100);
  lo.ground_truth_tol = j["lyapunov"].value("ground_truth_tol", lo.ground_truth_tol);
  lo.controller = j["lyapunov"].value("controller", lo.controller);
  r.cost_to_go = std::string(ToString(lo.cost_to_go));
  const lyapunov::DesignConstants c = lyapunov::DesignConstantsFromJson(j["constants"]);
  const VerifyState st = VerifyStateFromJson(j["state"]);
  LyapunovEvaluator ev(sc, c, lo);
  ev.Evaluate(st, &r.result);
  r.recorded = j.value("found", nlohmann::json::object());
  return r;
}

std::string DescribeResult(const LyapunovResult& r, const lyapunov::DesignConstants& c) {
  std::ostringstream s;
  s.precision(10);
  s << "  ok                 "
    << (r.ok ? "yes" : std::string("no: ") + std::string(Describe(r.failure))) << "\n"
    << "  L_c(k), L_c(k+1)   " << r.L_k << ", " << r.L_k1 << "\n"
    << "  J(k), J(k+1)       " << r.J_k << ", " << r.J_k1 << "\n"
    << "  dL_c               " << r.dL << "  (= |e|^2 diff " << r.dL_error << " + critic "
    << r.dL_critic << " + 2*Gamma*dJ " << r.dL_cost << ")\n"
    << "  bound (21)         " << r.bound21 << "\n"
    << "  dL_c - bound       " << r.margin << "  (tolerance " << r.tolerance << "; "
    << (r.bound_holds ? "bound holds" : "BOUND VIOLATED") << ")\n"
    << "  |e|, |u_e|         " << r.e_norm << " m, " << r.ue_norm << " rad/s  (UUB radii " << c.r_e
    << " m, " << c.r_ue << " rad/s; " << (r.outside_uub ? "outside" : "inside") << " the UUB set)\n"
    << "  |J|, |D|           " << r.J_norm << ", " << r.D_norm << "  (lambda_J " << c.lambda_J
    << ", K_J " << c.K_J << ")\n"
    << "  |G - G_d|          " << r.G_minus_Gd_norm << " m\n"
    << "  |e_c(k)|, |e_c(k+1)| " << r.ec_norm << ", " << r.ec_next_norm << "\n"
    << "  |e(k+1)|           " << r.e_next.norm()
    << " m (predicted by eq. 3: " << r.e_next_predicted.norm() << " m)\n"
    << "  trace residual     " << r.trace_residual << " (scale " << r.trace_scale << ")\n"
    << "  speed clamped      " << (r.clamped ? "yes" : "no") << "\n";
  if (r.solver_iterations > 0) {  // ground_truth
    s << "  ground truth       psi~(k) " << r.psi_ground_truth << ", Bellman slack dJ + psi~ "
      << r.bellman_slack << " (>= 0 by dynamic programming), Ipopt iterations "
      << r.solver_iterations << "\n";
  }
  return s.str();
}

}  // namespace lyapac::verify
