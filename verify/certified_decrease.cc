#include "verify/certified_decrease.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <memory>
#include <mutex>
#include <nlopt.hpp>
#include <random>
#include <stdexcept>
#include <thread>

#include "controller/actor_critic.h"
#include "controller/lyapunov_filter.h"
#include "controller/registry.h"
#include "controller/trajectory.h"
#include "ur/kinematics.h"

namespace lyapac::verify {

namespace {

// The registered controllers with a Lyapunov filter, for messages: "ac-certified, …".
std::string FilteredControllers() {
  std::string s;
  for (const controller::ControllerEntry& e : controller::Controllers()) {
    if (e.filtered) s += (s.empty() ? "" : ", ") + e.name;
  }
  return s;
}

// What defines one state: drawn from its index, or moved by the falsification search.
struct Draw {
  std::int64_t index = 0;
  Vector6d q = Vector6d::Zero();
  Vector3d e = Vector3d::Zero();
  double t = 0.0;
  bool network_actor = false;
  Vector6d u_hat = Vector6d::Zero();  ///< any-actor states
  std::uint64_t weight_seed = 0;      ///< network states
};

// Evaluates ΔV at a state for one thread (its own controller and kinematics scratch).
class Evaluator {
 public:
  Evaluator(const controller::RunSpec& s, const std::string& controller)
      : s_(s),
        ctl_(controller::MakeController(s, controller)),
        ref_(controller::MakeTrajectory(s.reference)),
        d0_(s.model),
        d1_(s.model) {
    filter_ = ctl_->lyapunov_filter();
    if (!filter_) {
      throw std::invalid_argument("controller: expected a controller with a Lyapunov filter (" +
                                  FilteredControllers() + "), got '" + controller + "'");
    }
    // The sampled step is q → q + T u: a controller that predicts across a latency computes u
    // for a later state, which this check does not model.
    if (ctl_->lookahead_periods() > 0) {
      throw std::invalid_argument(
          "plant.actuator: the certified decrease samples one step of the exact plant; the "
          "actuator '" +
          s.actuator.name + "' has a latency of " + std::to_string(ctl_->lookahead_periods()) +
          " periods (use plant.actuator=exact or ideal here; certify proves the latent case)");
    }
  }

  const controller::LyapunovFilterConstants& constants() const { return filter_->constants(); }
  // Whether the actor learns: then half the states use its own networks.
  bool learns() const { return ctl_->learns(); }

  // σ_min(J_pos(q)) in floating point, and J_pos into *J.
  double Sigma(const Vector6d& q, Matrix36d* J) {
    ur::ComputeKinematics(s_.model, q, &d0_);
    *J = d0_.J_position;
    return Eigen::JacobiSVD<Matrix36d>(*J).singularValues()[2];
  }

  // Fills V, ΔV, ratio and the filter's flags of a state (q in the region: the caller checks).
  void Evaluate(const Draw& d, CertifiedDecreaseState* out) {
    const double T = s_.common.sample_time_s;
    Matrix36d J;
    Sigma(d.q, &J);
    const Vector3d x = d0_.p_BE;
    const Vector3d x_d = x + d.e;
    const Vector3d G = ref_->Position(d.t + T) - ref_->Position(d.t);
    Vector6d u;
    if (d.network_actor) {
      SetNetworks(d.weight_seed);
      controller::StepOutput o;
      const int k = static_cast<int>(std::llround(d.t / T));
      ctl_->Step(k, d.q, x_d, x_d + G, &o);
      u = o.u;
      out->filter_flags = o.filter_flags;
    } else {
      controller::LyapunovFilterResult r;
      filter_->Filter(d.u_hat, d.e, G, J, &r);
      u = r.u;
      out->filter_flags = r.flags;
    }
    ur::ComputeForwardKinematics(s_.model, d.q + T * u, &d1_);
    const Vector3d e1 = x_d + G - d1_.p_BE;
    const Matrix3d& Q = s_.common.Q;
    out->index = d.index;
    out->q = d.q;
    out->e = d.e;
    out->t = d.t;
    out->network_actor = d.network_actor;
    out->V = 0.5 * d.e.dot(Q * d.e);
    out->dV = 0.5 * e1.dot(Q * e1) - out->V;
    out->ratio = out->dV / out->V;
  }

 private:
  void SetNetworks(std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    const auto& a = s_.options.Get<controller::ActorCriticOptions>();  // its init range
    const int h = ctl_->critic_network()->hidden();
    const double f = 10.0;
    controller::Network actor, critic;
    actor.activation = critic.activation = ctl_->critic_network()->activation;
    actor.Initialize(h, f * a.init_weight_min, f * a.init_weight_max, &rng);
    critic.Initialize(h, f * a.init_weight_min, f * a.init_weight_max, &rng);
    ctl_->SetWeights(actor, critic);
  }

  const controller::RunSpec& s_;
  std::unique_ptr<controller::KinematicController> ctl_;
  std::unique_ptr<controller::Trajectory> ref_;
  const controller::LyapunovFilter* filter_ = nullptr;
  ur::Ur10Data d0_, d1_;
};

// The state of index i: q uniform in the box, e and t as the header says.
Draw DrawState(const controller::RunSpec& s, const lyapunov::RegionSpec& box, double r,
               std::uint64_t seed, std::int64_t i, bool learns) {
  std::seed_seq seq{seed, static_cast<std::uint64_t>(i), std::uint64_t{0x5eed}};
  std::mt19937_64 rng(seq);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  std::normal_distribution<double> N(0.0, 1.0);
  Draw d;
  d.index = i;
  for (int j = 0; j < kNumJoints; ++j)
    d.q[j] = box.q_min_rad[j] + (box.q_max_rad[j] - box.q_min_rad[j]) * U(rng);
  Vector3d dir(N(rng), N(rng), N(rng));
  dir.normalize();
  const double E = box.error_max_m;
  const double norm = (i % 4 < 2) ? r * std::pow(E / r, U(rng))
                                  : std::cbrt(r * r * r + U(rng) * (E * E * E - r * r * r));
  d.e = std::max(norm, r) * dir;
  d.t = U(rng) * s.duration_s;
  d.network_actor = learns && (i % 2 == 0);
  for (int j = 0; j < kNumJoints; ++j)
    d.u_hat[j] = 2.0 * s.model.qd_max_rad_s[j] * (2 * U(rng) - 1);
  d.weight_seed = rng();
  return d;
}

void Record(const CertifiedDecreaseState& st, const controller::LyapunovFilterConstants& k,
            int keep, CertifiedDecreaseSummary* sum, std::vector<CertifiedDecreaseState>* worst) {
  ++sum->evaluated;
  if (st.filter_flags & controller::kFilterInfeasible) ++sum->infeasible;
  if (st.filter_flags & controller::kFilterActive) ++sum->filter_active;
  if (st.dV >= 0.0) ++sum->violations;
  const double V1 = st.V + st.dV;
  // ½ b(y)² = max((1 − α)V, ½ (y − δ)², ½ b_f²), y = √(2V) (the filter's RequiredBound).
  const double b = controller::RequiredBound(k, std::sqrt(2.0 * st.V));
  const double bound = 0.5 * b * b;
  if (V1 > bound * (1.0 + 1e-12)) ++sum->factor_violations;
  if (st.ratio > sum->max_ratio) {
    sum->max_ratio = st.ratio;
    sum->worst = st;
  }
  worst->push_back(st);
  std::sort(worst->begin(), worst->end(), [](const auto& a, const auto& b) {
    return a.ratio > b.ratio || (a.ratio == b.ratio && a.index < b.index);
  });
  if (static_cast<int>(worst->size()) > keep) worst->pop_back();
}

// One thread's share: indices i ≡ part (mod parts), merged in index order afterwards.
struct Part {
  CertifiedDecreaseSummary sum;
  std::vector<CertifiedDecreaseState> worst;
};

void RunPart(const controller::RunSpec& s, const CertifiedDecreaseOptions& o, int part, int parts,
             Part* out) {
  Evaluator ev(s, o.controller);
  const auto& k = ev.constants();
  const bool learns = ev.learns();
  Matrix36d J;
  for (std::int64_t i = part; i < o.samples; i += parts) {
    ++out->sum.drawn;
    const Draw d = DrawState(s, o.region, k.ball_radius_m, o.seed, i, learns);
    if (ev.Sigma(d.q, &J) < o.region.sigma_min_m) {
      ++out->sum.outside_region;
      continue;
    }
    CertifiedDecreaseState st;
    ev.Evaluate(d, &st);
    Record(st, k, o.falsify_starts, &out->sum, &out->worst);
  }
}

// Falsification: maximise ΔV/V over (q2..q5, e, t) from a worst state, the actor fixed.
void Falsify(const controller::RunSpec& s, const CertifiedDecreaseOptions& o,
             const std::vector<CertifiedDecreaseState>& starts, CertifiedDecreaseSummary* sum) {
  Evaluator ev(s, o.controller);
  const auto& box = o.region;
  const double r = ev.constants().ball_radius_m;
  const bool learns = ev.learns();
  for (const auto& st : starts) {
    const Draw base = DrawState(s, box, r, o.seed, st.index, learns);
    struct Ctx {
      Evaluator* ev;
      const Draw* base;
      const lyapunov::RegionSpec* box;
      double r;
      int evals = 0;
      CertifiedDecreaseState best;
    } ctx{&ev, &base, &box, r, 0, st};
    nlopt::opt opt(nlopt::LN_BOBYQA, 8);
    std::vector<double> lo(8), hi(8), x(8);
    for (int j = 0; j < 4; ++j) {
      lo[j] = box.q_min_rad[j + 1];
      hi[j] = box.q_max_rad[j + 1];
      x[j] = st.q[j + 1];
    }
    for (int j = 0; j < 3; ++j) {
      lo[4 + j] = -box.error_max_m;
      hi[4 + j] = box.error_max_m;
      x[4 + j] = st.e[j];
    }
    lo[7] = 0.0;
    hi[7] = s.duration_s;
    x[7] = st.t;
    opt.set_lower_bounds(lo);
    opt.set_upper_bounds(hi);
    opt.set_max_objective(
        [](const std::vector<double>& v, std::vector<double>&, void* p) {
          auto* c = static_cast<Ctx*>(p);
          ++c->evals;
          Draw d = *c->base;
          for (int j = 0; j < 4; ++j) d.q[j + 1] = v[j];
          d.e = Vector3d(v[4], v[5], v[6]);
          d.t = v[7];
          const double n = d.e.norm();
          Matrix36d J;
          if (n < c->r || n > c->box->error_max_m || c->ev->Sigma(d.q, &J) < c->box->sigma_min_m)
            return -2.0;  // outside the region (ΔV/V ≥ −1 inside)
          CertifiedDecreaseState st;
          c->ev->Evaluate(d, &st);
          if (st.ratio > c->best.ratio) c->best = st;
          return st.ratio;
        },
        &ctx);
    opt.set_maxeval(o.falsify_evals);
    opt.set_initial_step(std::vector<double>(8, 1e-3));
    double value = 0.0;
    try {
      opt.optimize(x, value);
    } catch (const std::exception&) {
      // roundoff or the budget: the best point seen is kept
    }
    sum->falsify_evaluations += ctx.evals;
    if (ctx.best.ratio > sum->falsify_best_ratio) {
      sum->falsify_best_ratio = ctx.best.ratio;
      sum->falsify_best = ctx.best;
    }
  }
}

}  // namespace

bool HasLyapunovFilter(const std::string& name) {
  const controller::ControllerEntry* entry = controller::FindController(name);
  return entry && entry->filtered;
}

CertifiedDecreaseSummary RunCertifiedDecrease(const controller::RunSpec& s,
                                              const CertifiedDecreaseOptions& o) {
  if (!HasLyapunovFilter(o.controller)) {
    throw std::invalid_argument(
        "controller: the certified decrease check needs a controller with a Lyapunov filter (" +
        FilteredControllers() + "), got '" + o.controller + "'");
  }
  if (o.samples < 1) throw std::invalid_argument("samples: expected at least 1");
  const int parts = std::max(1, o.threads);
  std::vector<Part> p(parts);
  std::vector<std::thread> pool;
  for (int i = 0; i < parts; ++i)
    pool.emplace_back(RunPart, std::cref(s), std::cref(o), i, parts, &p[i]);
  for (auto& t : pool) t.join();
  CertifiedDecreaseSummary sum;
  std::vector<CertifiedDecreaseState> worst;
  const Evaluator ev(s, o.controller);
  for (const Part& part : p) {
    sum.drawn += part.sum.drawn;
    sum.outside_region += part.sum.outside_region;
    sum.evaluated += part.sum.evaluated;
    sum.infeasible += part.sum.infeasible;
    sum.filter_active += part.sum.filter_active;
    sum.violations += part.sum.violations;
    sum.factor_violations += part.sum.factor_violations;
    for (const auto& w : part.worst) worst.push_back(w);
    const bool better =
        part.sum.worst &&
        (!sum.worst || part.sum.max_ratio > sum.max_ratio ||
         (part.sum.max_ratio == sum.max_ratio && part.sum.worst->index < sum.worst->index));
    if (better) {
      sum.max_ratio = part.sum.max_ratio;
      sum.worst = part.sum.worst;
    }
  }
  // Merge in a thread-independent order: by ratio, ties by index.
  std::sort(worst.begin(), worst.end(), [](const auto& a, const auto& b) {
    return a.ratio > b.ratio || (a.ratio == b.ratio && a.index < b.index);
  });
  if (static_cast<int>(worst.size()) > o.falsify_starts) worst.resize(o.falsify_starts);
  sum.controller = o.controller;
  sum.radius_m = ev.constants().ball_radius_m;
  sum.alpha = ev.constants().alpha;
  sum.error_max_m = o.region.error_max_m;
  sum.sigma_min_m = o.region.sigma_min_m;
  if (o.falsify_starts > 0 && o.falsify_evals > 0) Falsify(s, o, worst, &sum);
  return sum;
}

nlohmann::json ToJson(const CertifiedDecreaseSummary& s) {
  auto state = [](const std::optional<CertifiedDecreaseState>& st) {
    if (!st) return nlohmann::json();
    return nlohmann::json{{"index", st->index},
                          {"q_rad", std::vector<double>(st->q.data(), st->q.data() + 6)},
                          {"e_m", std::vector<double>(st->e.data(), st->e.data() + 3)},
                          {"t_s", st->t},
                          {"network_actor", st->network_actor},
                          {"V", st->V},
                          {"dV", st->dV},
                          {"dV_over_V", st->ratio},
                          {"filter_flags", st->filter_flags}};
  };
  return {{"controller", s.controller},
          {"definition",
           "dV = V(x_d(k+1) - f(q + T u)) - V(e), V = 1/2 e'Qe, true plant; states with float "
           "sigma_min(J_pos) >= s in the certificate's joint box, r <= |e| <= E"},
          {"radius_m", s.radius_m},
          {"error_max_m", s.error_max_m},
          {"sigma_min_m", s.sigma_min_m},
          {"alpha", s.alpha},
          {"drawn", s.drawn},
          {"outside_region", s.outside_region},
          {"evaluated", s.evaluated},
          {"filter_infeasible", s.infeasible},
          {"filter_active", s.filter_active},
          {"violations_dV_nonnegative", s.violations},
          {"violations_decrease_factor", s.factor_violations},
          {"max_dV_over_V", s.max_ratio},
          {"worst", state(s.worst)},
          {"falsification_best_dV_over_V", s.falsify_best_ratio},
          {"falsification_evaluations", s.falsify_evaluations},
          {"falsification_best", state(s.falsify_best)}};
}

}  // namespace lyapac::verify
