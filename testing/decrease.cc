// CheckLyapunovDecrease: the sampled one-step decrease of V(e) = ½eᵀQe on the true plant.
#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdio>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>

#include "testing/checks.h"
#include "testing/detail/json_util.h"
#include "ur/kinematics.h"
#include "verify/claims.h"

namespace lyapac::bounds {

using detail_json::ToJson;

LyapunovRegion LyapunovRegion::AroundJoints(const Vector6d& q, double half_width_rad) {
  LyapunovRegion r;
  r.q_min_rad = q.array() - half_width_rad;
  r.q_max_rad = q.array() + half_width_rad;
  return r;
}

bool LyapunovRegion::IsValid(std::string* why) const {
  auto fail = [why](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  for (int j = 0; j < 6; ++j) {
    if (!(std::isfinite(q_min_rad(j)) && std::isfinite(q_max_rad(j)) &&
          q_min_rad(j) <= q_max_rad(j))) {
      return fail("region.q_min_rad/q_max_rad: expected finite q_min <= q_max, got [" +
                  std::to_string(q_min_rad(j)) + ", " + std::to_string(q_max_rad(j)) +
                  "] at joint " + std::to_string(j + 1));
    }
  }
  if (!(error_min_m > 0.0 && std::isfinite(error_min_m))) {
    return fail("region.error_min_m: expected > 0, got " + std::to_string(error_min_m));
  }
  if (!(error_max_m >= error_min_m && std::isfinite(error_max_m))) {
    return fail("region.error_max_m: expected >= error_min_m (" + std::to_string(error_min_m) +
                "), got " + std::to_string(error_max_m));
  }
  if (!(duration_s > 0.0 && std::isfinite(duration_s))) {
    return fail("region.duration_s: expected > 0, got " + std::to_string(duration_s));
  }
  return true;
}

bool LyapunovDecreaseOptions::IsValid(std::string* why) const {
  if (samples < 1) {
    if (why) *why = "options.samples: expected >= 1, got " + std::to_string(samples);
    return false;
  }
  return true;
}

namespace {

// Uniform [0, 1) from 53 random bits (the same numbers on every standard library).
double Uniform(std::mt19937_64* rng) { return static_cast<double>((*rng)() >> 11) * 0x1p-53; }

// V = ½ eᵀQe.
double V(const Matrix3d& Q, const Vector3d& e) { return 0.5 * e.dot(Q * e); }

// One step of the controller (after Reset) from q with x_d, x_d_next, on the true plant.
void EvaluateStep(controller::KinematicController* c, ur::Ur10Data* data, DecreaseState* s) {
  c->Reset();
  controller::StepOutput out;
  // After Reset nothing is in flight: a controller that predicts across a latency acts on q
  // itself when the reference "ahead" is this step's.
  const controller::ReferenceAhead ahead{s->x_d, s->x_d_next};
  s->status =
      c->Step(0, s->q, s->x_d, s->x_d_next, &out, c->lookahead_periods() > 0 ? &ahead : nullptr);
  s->u = out.u;
  const double T = c->common().sample_time_s;
  const Vector6d q_next = s->q + T * out.u;
  ur::ComputeForwardKinematics(c->model(), q_next, data);
  s->e_next = s->x_d_next - data->p_BE;
  const Matrix3d& Q = c->common().Q;
  s->V = V(Q, s->e);
  s->dV = V(Q, s->e_next) - s->V;
  s->ratio = s->status == controller::StepStatus::kOk ? s->dV / s->V
                                                      : std::numeric_limits<double>::infinity();
}

// The draw `index` of the region.
void DrawState(const LyapunovRegion& r, const controller::Trajectory& ref, double T,
               std::mt19937_64* rng, const ur::UrModel& model, ur::Ur10Data* data,
               DecreaseState* s) {
  for (int j = 0; j < 6; ++j) {
    s->q(j) = r.q_min_rad(j) + (r.q_max_rad(j) - r.q_min_rad(j)) * Uniform(rng);
  }
  Vector3d dir;
  do {
    for (int i = 0; i < 3; ++i) {
      // Box-Muller: a standard normal per coordinate gives a uniform direction.
      const double u1 = 1.0 - Uniform(rng), u2 = Uniform(rng);
      dir(i) = std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
    }
  } while (dir.norm() < 1e-12);
  const double norm = r.error_min_m + (r.error_max_m - r.error_min_m) * Uniform(rng);
  s->e = norm * dir.normalized();
  s->t_s = r.duration_s * Uniform(rng);
  ur::ComputeForwardKinematics(model, s->q, data);
  s->x_d = data->p_BE + s->e;
  s->x_d_next = s->x_d + (ref.Position(s->t_s + T) - ref.Position(s->t_s));
}

nlohmann::json StateJson(const LyapunovDecreaseResult& r) {
  const DecreaseState& w = r.worst;
  return {{"kind", std::string(verify::kLyapunovDecreaseClaim)},
          {"what",
           "one controller step after Reset() from q with x_d(k), x_d(k+1) on the true "
           "plant; replay with lyapac::testing::ReplayLyapunovDecrease(file, controller)"},
          {"controller", r.controller},
          {"index", w.index},
          {"k", 0},
          {"q", ToJson(w.q)},
          {"e", ToJson(w.e)},
          {"x_d", ToJson(w.x_d)},
          {"x_d_next", ToJson(w.x_d_next)},
          {"t_s", w.t_s},
          {"constants", {{"sample_time_s", r.sample_time_s}, {"Q", ToJson(r.Q)}}},
          {"region",
           {{"q_min_rad", ToJson(r.region.q_min_rad)},
            {"q_max_rad", ToJson(r.region.q_max_rad)},
            {"error_min_m", r.region.error_min_m},
            {"error_max_m", r.region.error_max_m}}},
          {"found",
           {{"V", w.V},
            {"dV", w.dV},
            {"ratio", w.ratio},
            {"u", ToJson(w.u)},
            {"e_next", ToJson(w.e_next)},
            {"status", std::string(controller::ToString(w.status))}}}};
}

std::string Vec(const Eigen::Ref<const Eigen::VectorXd>& v) {
  std::ostringstream s;
  s.precision(9);
  s << "[";
  for (Eigen::Index i = 0; i < v.size(); ++i) s << (i ? ", " : "") << v(i);
  s << "]";
  return s.str();
}

}  // namespace

LyapunovDecreaseResult CheckLyapunovDecrease(const ControllerFactory& make,
                                             const LyapunovRegion& region,
                                             const LyapunovDecreaseOptions& options) {
  std::string why;
  if (!region.IsValid(&why) || !options.IsValid(&why)) throw std::invalid_argument(why);
  std::unique_ptr<controller::KinematicController> c = make ? make() : nullptr;
  if (!c) throw std::invalid_argument("controller factory: expected a controller, got null");
  LyapunovDecreaseResult r;
  r.controller = std::string(c->name());
  r.sample_time_s = c->common().sample_time_s;
  r.Q = c->common().Q;
  r.region = region;
  const auto ref = controller::MakeTrajectory(region.reference);
  ur::Ur10Data data(c->model());
  std::mt19937_64 rng(options.seed);
  r.max_ratio = -std::numeric_limits<double>::infinity();
  for (std::int64_t i = 0; i < options.samples; ++i) {
    DecreaseState s;
    s.index = i;
    DrawState(region, *ref, r.sample_time_s, &rng, c->model(), &data, &s);
    EvaluateStep(c.get(), &data, &s);
    ++r.evaluated;
    const bool violates = s.status != controller::StepStatus::kOk || !(s.dV < 0.0);
    r.violations += violates ? 1 : 0;
    if (s.ratio > r.max_ratio || r.worst.index < 0) {
      r.max_ratio = s.ratio;
      r.worst = s;
    }
  }
  if (r.violations > 0) {
    r.counterexample_file = WriteCounterexampleFile(
        options.counterexample_dir, std::string(verify::kLyapunovDecreaseClaim), StateJson(r));
  }
  return r;
}

std::string LyapunovDecreaseResult::Describe() const {
  char b[512];
  std::snprintf(b, sizeof b,
                "%s: ΔV ≥ 0 at %lld of %lld states with %.6g m ≤ ‖e‖ ≤ %.6g m (V = ½eᵀQe, true "
                "plant, one step); max ΔV/V = %.9g\n",
                controller.c_str(), static_cast<long long>(violations),
                static_cast<long long>(evaluated), region.error_min_m, region.error_max_m,
                max_ratio);
  std::string s = b;
  std::snprintf(b, sizeof b,
                "worst state #%lld: ΔV = %.9g, V = %.9g, ‖e‖ = %.6g m, ‖e(k+1)‖ = %.6g m, t = "
                "%.6g s, step status %s\n",
                static_cast<long long>(worst.index), worst.dV, worst.V, worst.e.norm(),
                worst.e_next.norm(), worst.t_s,
                std::string(controller::ToString(worst.status)).c_str());
  s += b;
  s += "  q = " + Vec(worst.q) + " rad\n  e = " + Vec(worst.e) + " m\n  u = " + Vec(worst.u) +
       " rad/s\n";
  const Vector3d eig = Q.selfadjointView<Eigen::Upper>().eigenvalues();
  std::snprintf(b, sizeof b, "constants: T = %.6g s, ‖Q‖ = λ_max(Q) = %.6g, λ_min(Q) = %.6g\n",
                sample_time_s, eig.maxCoeff(), eig.minCoeff());
  s += b;
  if (!counterexample_file.empty()) {
    s += "counterexample: " + counterexample_file +
         " (replay: lyapac::testing::ReplayLyapunovDecrease(file, controller))\n";
  }
  return s;
}

DecreaseState ReplayLyapunovDecrease(const std::string& file,
                                     controller::KinematicController* controller) {
  using detail_json::Field;
  using detail_json::VectorFromJson;
  if (!controller) throw std::invalid_argument("controller: expected one, got null");
  const nlohmann::json j = detail_json::ReadJsonFile(file);
  DecreaseState s;
  s.index = Field(j, "index", file).get<std::int64_t>();
  s.q = VectorFromJson<Vector6d>(Field(j, "q", file), file + ": q");
  s.e = VectorFromJson<Vector3d>(Field(j, "e", file), file + ": e");
  s.x_d = VectorFromJson<Vector3d>(Field(j, "x_d", file), file + ": x_d");
  s.x_d_next = VectorFromJson<Vector3d>(Field(j, "x_d_next", file), file + ": x_d_next");
  s.t_s = Field(j, "t_s", file).get<double>();
  ur::Ur10Data data(controller->model());
  EvaluateStep(controller, &data, &s);
  return s;
}

}  // namespace lyapac::bounds
