#include "lyapunov/certificate.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "lyapunov/bisection.h"

namespace lyapac::lyapunov {

using nlohmann::json;

char ToChar(LeafStatus s) {
  switch (s) {
    case LeafStatus::kProved:
      return 'p';
    case LeafStatus::kFailed:
      return 'f';
    case LeafStatus::kUndecided:
      return 'u';
    case LeafStatus::kExcluded:
      return 'x';
    case LeafStatus::kBelowBarrier:
      return 'b';
  }
  return '?';
}

LeafStatus LeafStatusFromChar(char c) {
  if (c == 'p') return LeafStatus::kProved;
  if (c == 'f') return LeafStatus::kFailed;
  if (c == 'u') return LeafStatus::kUndecided;
  if (c == 'x') return LeafStatus::kExcluded;
  if (c == 'b') return LeafStatus::kBelowBarrier;
  throw std::invalid_argument(
      std::string("leaf status: expected 'p', 'f', 'u', 'x' or 'b', got '") + c + "'");
}

double Certificate::constant(std::string_view name) const {
  for (const CertifiedConstant& k : constants) {
    if (k.name == name) return k.value;
  }
  throw std::invalid_argument("certificate constant '" + std::string(name) + "': missing");
}

namespace {

constexpr const char* kFormat = "lyapac-certificate/2";

// A double that may be NaN or infinite: JSON null for NaN, strings for ±inf.
json Num(double x) {
  if (std::isnan(x)) return nullptr;
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  return x;
}

double NumFrom(const json& j) {
  if (j.is_null()) return std::numeric_limits<double>::quiet_NaN();
  if (j.is_string()) {
    const std::string s = j.get<std::string>();
    if (s == "inf") return std::numeric_limits<double>::infinity();
    if (s == "-inf") return -std::numeric_limits<double>::infinity();
    throw std::invalid_argument("expected a number, got '" + s + "'");
  }
  return j.get<double>();
}

// j[key] with the dotted path in the error message.
const json& At(const json& j, const char* key, const std::string& where) {
  if (!j.is_object() || !j.contains(key)) {
    throw std::invalid_argument("certificate field '" + where + key + "': missing");
  }
  return j.at(key);
}

template <typename T>
T Get(const json& j, const char* key, const std::string& where) {
  try {
    return At(j, key, where).get<T>();
  } catch (const json::exception& e) {
    throw std::invalid_argument("certificate field '" + where + key + "': " + e.what());
  }
}

double GetNum(const json& j, const char* key, const std::string& where) {
  try {
    return NumFrom(At(j, key, where));
  } catch (const json::exception& e) {
    throw std::invalid_argument("certificate field '" + where + key + "': " + e.what());
  }
}

template <int N>
json Vec(const Eigen::Matrix<double, N, 1>& v) {
  return std::vector<double>(v.data(), v.data() + N);
}

template <int N>
Eigen::Matrix<double, N, 1> VecFrom(const json& j, const char* key, const std::string& where) {
  const auto v = Get<std::vector<double>>(j, key, where);
  if (static_cast<int>(v.size()) != N) {
    throw std::invalid_argument("certificate field '" + where + key + "': expected " +
                                std::to_string(N) + " numbers, got " + std::to_string(v.size()));
  }
  return Eigen::Map<const Eigen::Matrix<double, N, 1>>(v.data());
}

template <int R, int C>
json Mat(const Eigen::Matrix<double, R, C>& M) {
  json rows = json::array();
  for (int r = 0; r < R; ++r) {
    std::vector<double> row(C);
    for (int c = 0; c < C; ++c) row[c] = M(r, c);
    rows.push_back(row);
  }
  return rows;
}

template <int R, int C>
Eigen::Matrix<double, R, C> MatFrom(const json& j, const char* key, const std::string& where) {
  const auto rows = Get<std::vector<std::vector<double>>>(j, key, where);
  Eigen::Matrix<double, R, C> M;
  if (static_cast<int>(rows.size()) != R) {
    throw std::invalid_argument("certificate field '" + where + key + "': expected " +
                                std::to_string(R) + " rows");
  }
  for (int r = 0; r < R; ++r) {
    if (static_cast<int>(rows[r].size()) != C) {
      throw std::invalid_argument("certificate field '" + where + key + "': expected " +
                                  std::to_string(C) + " columns");
    }
    for (int c = 0; c < C; ++c) M(r, c) = rows[r][c];
  }
  return M;
}

json ModelJson(const ur::UrModel& m) {
  json dh = json::array();
  for (const ur::DhJoint& d : m.dh) {
    dh.push_back({{"a_m", d.a_m},
                  {"d_m", d.d_m},
                  {"alpha_rad", d.alpha_rad},
                  {"theta_offset_rad", d.theta_offset_rad}});
  }
  return {{"name", std::string(ur::ToString(m.type))},
          {"frame", std::string(ur::ToString(m.frame))},
          {"dh", dh},
          {"T_flange_tool", Mat(m.T_flange_tool)},
          {"qd_max_rad_s", Vec(m.qd_max_rad_s)}};
}

ur::UrModel ModelFrom(const json& j) {
  const std::string w = "model.";
  ur::UrModel m = ur::MakeModel(ur::ModelTypeFromString(Get<std::string>(j, "name", w)),
                                ur::BaseFrameFromString(Get<std::string>(j, "frame", w)));
  const json& dh = At(j, "dh", w);
  if (!dh.is_array() || dh.size() != kNumJoints) {
    throw std::invalid_argument("certificate field 'model.dh': expected 6 joints");
  }
  for (int i = 0; i < kNumJoints; ++i) {
    const std::string wi = w + "dh." + std::to_string(i) + ".";
    m.dh[i] = {GetNum(dh[i], "a_m", wi), GetNum(dh[i], "d_m", wi), GetNum(dh[i], "alpha_rad", wi),
               GetNum(dh[i], "theta_offset_rad", wi)};
  }
  m.T_flange_tool = MatFrom<4, 4>(j, "T_flange_tool", w);
  m.qd_max_rad_s = VecFrom<6>(j, "qd_max_rad_s", w);
  return m;
}

json FilterJson(const controller::LyapunovFilterConstants& f) {
  return {{"sample_time_s", f.sample_time_s},
          {"Q", Mat(f.Q)},
          {"L", Mat(f.L)},
          {"lambda_min_Q", f.lambda_min_Q},
          {"lambda_max_Q", f.lambda_max_Q},
          {"H_m", f.H_m},
          {"c", f.c},
          {"alpha", f.alpha},
          {"decrease_step", f.decrease_step},
          {"ball_radius_m", f.ball_radius_m},
          {"b_floor", f.b_floor},
          {"margin_rel", f.margin_rel},
          {"margin_abs", f.margin_abs},
          {"qd_max_rad_s", Vec(f.qd_max_rad_s)},
          {"actuator", f.actuator},
          {"quantum_rad_s", f.quantum_rad_s},
          {"residual_bound_rad", f.residual_bound_rad},
          {"jacobian_bound", f.jacobian_bound},
          {"margin_actuator", f.margin_actuator},
          {"latency_periods", f.latency_periods},
          {"ramp_accel_rad_s2", f.ramp_accel_rad_s2},
          {"rate_step_rad_s", f.rate_step_rad_s},
          {"speed_margin_rad_s", f.speed_margin_rad_s},
          {"barrier",
           {{"enabled", f.barrier},
            {"h_min", f.barrier_h_min},
            {"gamma", f.barrier_gamma},
            {"hessian_bound", f.barrier_hessian_bound},
            {"margin_abs", f.barrier_margin_abs},
            {"margin_rel", f.barrier_margin_rel}}}};
}

controller::LyapunovFilterConstants FilterFrom(const json& j) {
  const std::string w = "filter.";
  controller::LyapunovFilterConstants f;
  f.sample_time_s = GetNum(j, "sample_time_s", w);
  f.Q = MatFrom<3, 3>(j, "Q", w);
  f.L = MatFrom<3, 3>(j, "L", w);
  f.lambda_min_Q = GetNum(j, "lambda_min_Q", w);
  f.lambda_max_Q = GetNum(j, "lambda_max_Q", w);
  f.H_m = GetNum(j, "H_m", w);
  f.c = GetNum(j, "c", w);
  f.alpha = GetNum(j, "alpha", w);
  // Absent in certificates made before the decrease cap: none.
  f.decrease_step = j.contains("decrease_step") ? GetNum(j, "decrease_step", w) : 0.0;
  f.ball_radius_m = GetNum(j, "ball_radius_m", w);
  f.b_floor = GetNum(j, "b_floor", w);
  f.margin_rel = GetNum(j, "margin_rel", w);
  f.margin_abs = GetNum(j, "margin_abs", w);
  f.qd_max_rad_s = VecFrom<6>(j, "qd_max_rad_s", w);
  // Absent in certificates made before the actuator: the exact one.
  if (j.contains("actuator")) {
    f.actuator = Get<std::string>(j, "actuator", w);
    f.quantum_rad_s = GetNum(j, "quantum_rad_s", w);
    f.residual_bound_rad = GetNum(j, "residual_bound_rad", w);
    f.jacobian_bound = GetNum(j, "jacobian_bound", w);
    f.margin_actuator = GetNum(j, "margin_actuator", w);
  }
  // Absent in certificates made before the ramp was modelled: not modelled.
  if (j.contains("ramp_accel_rad_s2")) {
    f.ramp_accel_rad_s2 = GetNum(j, "ramp_accel_rad_s2", w);
    f.rate_step_rad_s = GetNum(j, "rate_step_rad_s", w);
    f.speed_margin_rad_s = GetNum(j, "speed_margin_rad_s", w);
  }
  // Absent in certificates made before the latency was predicted: none predicted.
  if (j.contains("latency_periods")) {
    const double d = GetNum(j, "latency_periods", w);
    if (!(d >= 0.0 && d < 16.0 && d == std::floor(d))) {
      throw std::invalid_argument("filter.latency_periods: expected an integer 0..15, got " +
                                  std::to_string(d));
    }
    f.latency_periods = static_cast<int>(d);
  }
  // Absent in certificates made before the singularity barrier: off.
  if (j.contains("barrier")) {
    const json& b = At(j, "barrier", w);
    const std::string wb = w + "barrier.";
    f.barrier = Get<bool>(b, "enabled", wb);
    f.barrier_h_min = GetNum(b, "h_min", wb);
    f.barrier_gamma = GetNum(b, "gamma", wb);
    f.barrier_hessian_bound = GetNum(b, "hessian_bound", wb);
    f.barrier_margin_abs = GetNum(b, "margin_abs", wb);
    f.barrier_margin_rel = GetNum(b, "margin_rel", wb);
  }
  return f;
}

json ReferenceJson(const controller::TrajectoryOptions& r) {
  return {{"type", std::string(controller::ToString(r.type))},
          {"center_m", Vec(r.center_m)},
          {"axis_sin_m", Vec(r.axis_sin_m)},
          {"axis_cos_m", Vec(r.axis_cos_m)},
          {"angular_speed_rad_s", r.angular_speed_rad_s},
          {"phase_rad", r.phase_rad},
          {"radius_m", r.radius_m},
          {"normal", Vec(r.normal)},
          {"start_m", Vec(r.start_m)},
          {"end_m", Vec(r.end_m)},
          {"line_duration_s", r.line_duration_s},
          {"csv_path", r.csv_path}};
}

controller::TrajectoryOptions ReferenceFrom(const json& j) {
  const std::string w = "region.reference.";
  controller::TrajectoryOptions r;
  r.type = controller::TrajectoryTypeFromString(Get<std::string>(j, "type", w));
  r.center_m = VecFrom<3>(j, "center_m", w);
  r.axis_sin_m = VecFrom<3>(j, "axis_sin_m", w);
  r.axis_cos_m = VecFrom<3>(j, "axis_cos_m", w);
  r.angular_speed_rad_s = GetNum(j, "angular_speed_rad_s", w);
  r.phase_rad = GetNum(j, "phase_rad", w);
  r.radius_m = GetNum(j, "radius_m", w);
  r.normal = VecFrom<3>(j, "normal", w);
  r.start_m = VecFrom<3>(j, "start_m", w);
  r.end_m = VecFrom<3>(j, "end_m", w);
  r.line_duration_s = GetNum(j, "line_duration_s", w);
  r.csv_path = Get<std::string>(j, "csv_path", w);
  return r;
}

json RegionJson(const CertificateRegionData& r) {
  return {{"q_min_rad", Vec(r.q_min_rad)},
          {"q_max_rad", Vec(r.q_max_rad)},
          {"sigma_min_m", r.sigma_min_m},
          {"error_max_m", r.error_max_m},
          {"G_max_m", Num(r.G_max_m)},
          {"G_max_how", r.G_max_how},
          {"reference_speed_bound_m_s", Num(r.reference_speed_bound_m_s)},
          {"reference_accel_bound_m_s2", Num(r.reference_accel_bound_m_s2)},
          {"reference_type", r.reference_type},
          {"reference", ReferenceJson(r.reference)}};
}

CertificateRegionData RegionFrom(const json& j) {
  const std::string w = "region.";
  CertificateRegionData r;
  r.q_min_rad = VecFrom<6>(j, "q_min_rad", w);
  r.q_max_rad = VecFrom<6>(j, "q_max_rad", w);
  r.sigma_min_m = GetNum(j, "sigma_min_m", w);
  r.error_max_m = GetNum(j, "error_max_m", w);
  r.G_max_m = GetNum(j, "G_max_m", w);
  r.G_max_how = Get<std::string>(j, "G_max_how", w);
  r.reference_speed_bound_m_s = GetNum(j, "reference_speed_bound_m_s", w);
  r.reference_accel_bound_m_s2 = GetNum(j, "reference_accel_bound_m_s2", w);
  r.reference_type = Get<std::string>(j, "reference_type", w);
  r.reference = ReferenceFrom(At(j, "reference", w));
  return r;
}

json CountsJson(const SearchCounts& c) {
  return {{"explored", c.explored},
          {"proved", c.proved},
          {"undecided", c.undecided},
          {"failed", c.failed},
          {"excluded", c.excluded},
          {"below_barrier", c.below_barrier},
          {"max_depth_reached", c.max_depth_reached}};
}

SearchCounts CountsFrom(const json& j, const std::string& w) {
  SearchCounts c;
  c.explored = Get<long long>(j, "explored", w);
  c.proved = Get<long long>(j, "proved", w);
  c.undecided = Get<long long>(j, "undecided", w);
  c.failed = Get<long long>(j, "failed", w);
  c.excluded = Get<long long>(j, "excluded", w);
  // Absent in certificates made before the barrier: none.
  if (j.contains("below_barrier")) c.below_barrier = Get<long long>(j, "below_barrier", w);
  c.max_depth_reached = Get<int>(j, "max_depth_reached", w);
  return c;
}

json NumVec(const std::vector<double>& v) {
  json a = json::array();
  for (double x : v) a.push_back(Num(x));
  return a;
}

std::vector<double> NumVecFrom(const json& j, const char* key, const std::string& w) {
  const json& a = At(j, key, w);
  if (!a.is_array()) throw std::invalid_argument("certificate field '" + w + key + "': not a list");
  std::vector<double> v;
  v.reserve(a.size());
  for (const json& x : a) v.push_back(NumFrom(x));
  return v;
}

}  // namespace

namespace {

json SearchJson(const Certificate& c) {
  json q = {{"branched_joints", c.branched_joints},
            {"fixed_joints", c.fixed_joints},
            {"fixed_values_rad", c.fixed_values_rad},
            {"split_depth", c.split_depth},
            {"max_depth", c.max_depth},
            {"max_boxes", c.max_boxes},
            {"base_depth", c.base_depth},
            {"seeds", c.seeds},
            {"seed_margin_rad", c.seed_margin_rad},
            {"counts", CountsJson(c.joint_counts)},
            {"leaves",
             {{"path", c.joint_leaves.path},
              {"status", c.joint_leaves.status},
              {"sigma_lower_m", NumVec(c.joint_leaves.sigma_lower_m)}}}};
  const ErrorLeaves& e = c.error_leaves;
  json y = {{"y_max", c.y_max},
            {"y_rho", c.y_rho},
            {"max_depth", c.y_max_depth},
            {"counts", CountsJson(c.error_counts)},
            {"leaves",
             {{"path", e.path},
              {"status", e.status},
              {"kappa", NumVec(e.kappa)},
              {"U_upper", NumVec(e.U_upper)},
              {"feasibility_upper", NumVec(e.feasibility_upper)},
              {"decrease_upper", NumVec(e.decrease_upper)}}}};
  return {{"joints", q}, {"error", y}};
}

void SearchFrom(const json& j, Certificate* c) {
  const std::string w = "search.joints.";
  const json& q = At(j, "joints", "search.");
  c->branched_joints = Get<std::vector<int>>(q, "branched_joints", w);
  c->fixed_joints = Get<std::vector<int>>(q, "fixed_joints", w);
  c->fixed_values_rad = NumVecFrom(q, "fixed_values_rad", w);
  c->split_depth = Get<int>(q, "split_depth", w);
  c->max_depth = Get<int>(q, "max_depth", w);
  c->max_boxes = Get<long long>(q, "max_boxes", w);
  c->base_depth = Get<int>(q, "base_depth", w);
  c->seeds = Get<long long>(q, "seeds", w);
  // Absent in certificates made before it: the run states alone.
  c->seed_margin_rad = q.contains("seed_margin_rad") ? Get<double>(q, "seed_margin_rad", w) : 0.0;
  c->joint_counts = CountsFrom(At(q, "counts", w), w + "counts.");
  const json& ql = At(q, "leaves", w);
  c->joint_leaves.path = Get<std::vector<std::string>>(ql, "path", w + "leaves.");
  c->joint_leaves.status = Get<std::string>(ql, "status", w + "leaves.");
  c->joint_leaves.sigma_lower_m = NumVecFrom(ql, "sigma_lower_m", w + "leaves.");
  const std::string wy = "search.error.";
  const json& y = At(j, "error", "search.");
  c->y_max = GetNum(y, "y_max", wy);
  c->y_rho = GetNum(y, "y_rho", wy);
  c->y_max_depth = Get<int>(y, "max_depth", wy);
  c->error_counts = CountsFrom(At(y, "counts", wy), wy + "counts.");
  const json& yl = At(y, "leaves", wy);
  const std::string wl = wy + "leaves.";
  c->error_leaves.path = Get<std::vector<std::string>>(yl, "path", wl);
  c->error_leaves.status = Get<std::string>(yl, "status", wl);
  c->error_leaves.kappa = NumVecFrom(yl, "kappa", wl);
  c->error_leaves.U_upper = NumVecFrom(yl, "U_upper", wl);
  c->error_leaves.feasibility_upper = NumVecFrom(yl, "feasibility_upper", wl);
  c->error_leaves.decrease_upper = NumVecFrom(yl, "decrease_upper", wl);
}

json FailureJson(const CertificateFailure& f) {
  if (!f.present) return nullptr;
  return {{"obligation", f.obligation}, {"path", f.path},       {"box_lo", NumVec(f.box_lo)},
          {"box_hi", NumVec(f.box_hi)}, {"message", f.message}, {"numbers", f.numbers}};
}

CertificateFailure FailureFrom(const json& j) {
  CertificateFailure f;
  if (j.is_null()) return f;
  const std::string w = "first_failure.";
  f.present = true;
  f.obligation = Get<std::string>(j, "obligation", w);
  f.path = Get<std::string>(j, "path", w);
  f.box_lo = NumVecFrom(j, "box_lo", w);
  f.box_hi = NumVecFrom(j, "box_hi", w);
  f.message = Get<std::string>(j, "message", w);
  f.numbers = At(j, "numbers", w);
  return f;
}

json ConstantsJson(const std::vector<CertifiedConstant>& ks) {
  json a = json::array();
  for (const CertifiedConstant& k : ks) {
    a.push_back({{"name", k.name}, {"value", Num(k.value)}, {"bound", k.bound}, {"how", k.how}});
  }
  return a;
}

std::vector<CertifiedConstant> ConstantsFrom(const json& j) {
  if (!j.is_array()) throw std::invalid_argument("certificate field 'constants': not a list");
  std::vector<CertifiedConstant> ks;
  for (std::size_t i = 0; i < j.size(); ++i) {
    const std::string w = "constants." + std::to_string(i) + ".";
    ks.push_back({Get<std::string>(j[i], "name", w), GetNum(j[i], "value", w),
                  Get<std::string>(j[i], "bound", w), Get<std::string>(j[i], "how", w)});
  }
  return ks;
}

json RunsJson(const std::vector<RunCoverage>& runs) {
  json a = json::array();
  for (const RunCoverage& r : runs) {
    a.push_back({{"controller", r.controller},
                 {"t0_s", r.t0_s},
                 {"sample_time_s", r.sample_time_s},
                 {"steps", r.step_status.size()},
                 {"covered", r.covered},
                 {"entry_step", r.entry_step},
                 {"entry_s", Num(r.entry_s)},
                 {"uncovered_steps_after_entry", r.uncovered_steps_after},
                 {"covered_from_step", r.covered_from_step},
                 {"covered_from_s", Num(r.covered_from_s)},
                 {"steps_in_region", r.steps_in_region},
                 {"steps_in_ball", r.steps_in_ball},
                 {"steps_uncovered", r.steps_uncovered},
                 {"step_status", r.step_status}});
  }
  return a;
}

std::vector<RunCoverage> RunsFrom(const json& j) {
  if (!j.is_array()) throw std::invalid_argument("certificate field 'runs': not a list");
  std::vector<RunCoverage> runs;
  for (std::size_t i = 0; i < j.size(); ++i) {
    const std::string w = "runs." + std::to_string(i) + ".";
    RunCoverage r;
    r.controller = Get<std::string>(j[i], "controller", w);
    r.t0_s = GetNum(j[i], "t0_s", w);
    r.sample_time_s = GetNum(j[i], "sample_time_s", w);
    r.step_status = Get<std::string>(j[i], "step_status", w);
    SummarizeRunCoverage(&r);
    runs.push_back(std::move(r));
  }
  return runs;
}

}  // namespace

json ToJson(const Certificate& c) {
  json j;
  j["format"] = kFormat;
  j["holds"] = c.holds;
  j["radius_m"] = Num(c.radius_m);
  j["alpha"] = c.filter.alpha;  // the filter's α again, at the top level for a reader
  j["any_actor_output"] = true;
  j["statement"] = c.statement;
  j["certified_region"] = {
      {"definition",
       "the union of the proved (P1) leaves' boxes (with joints 1 and 6 in the joint box): a sound "
       "inner approximation of {q in the joint box : sigma_min(J_pos(q)) >= s}; excluded and "
       "undecided leaves are not part of it"},
      {"proved_leaves", c.joint_counts.proved},
      {"excluded_leaves", c.joint_counts.excluded},
      {"undecided_leaves", c.joint_counts.undecided},
      {"below_barrier_leaves", c.joint_counts.below_barrier},
      {"barrier_region_complete", c.barrier_region_complete}};
  if (c.filter.barrier) {
    j["certified_region"]["barrier_statement"] =
        "with the filter's barrier h = 1/tr((J_pos J_pos^T)^-1) >= h_min: every (P1) leaf is "
        "proved or below the barrier (h < h_min proved on its box), so every q in the joint box "
        "with h(q) >= h_min lies in the region (barrier_region_complete)";
  }
  j["model"] = ModelJson(c.model);
  j["filter"] = FilterJson(c.filter);
  j["region"] = RegionJson(c.region);
  j["constants"] = ConstantsJson(c.constants);
  j["search"] = SearchJson(c);
  j["decrease"] = {{"filter_covers_remainder", c.filter_covers_remainder},
                   {"invariant_ball_proved", c.invariant_ball_proved}};
  j["first_failure"] = FailureJson(c.first_failure);
  j["runs_covered"] = c.runs_covered;
  j["runs"] = RunsJson(c.runs);
  if (c.rate.computed) {
    j["rate"] = {{"statement",
                  "from the scenario's start, ||e|| <= target_m after at most t_cert_s (steps "
                  "periods), as y(k+1) <= max(sqrt(1 - alpha) y(k), y(k) - decrease_step) on "
                  "every step in the region above the ball (the second term when the filter "
                  "has a decrease cap): holds when the certificate holds and the start is in the "
                  "region, for a run that stays in the region with the actuator inside W"},
                 {"holds", c.rate.holds},
                 {"why_not", c.rate.why_not},
                 {"target_m", c.rate.target_m},
                 {"from_error_m", c.rate.from_error_m},
                 {"steps", c.rate.steps},
                 {"t_cert_s", c.rate.t_cert_s},
                 {"measured_s", Num(c.rate.measured_s)}};
  }
  if (c.volume.samples > 0) {
    const RegionVolume& v = c.volume;
    j["region_volume"] = {
        {"statement",
         "sampled, not proved: of `samples` joint vectors drawn uniformly from the joint box "
         "(seed), `regular` have sigma_min(J_pos) >= s in floating point, `proved_regular` of "
         "those lie in the certified region; fraction = proved_regular / regular (95 % Wilson "
         "interval), `proved` counts all samples in the region"},
        {"samples", v.samples},
        {"seed", v.seed},
        {"regular", v.regular},
        {"proved_regular", v.proved_regular},
        {"proved", v.proved},
        {"fraction", Num(v.fraction)},
        {"fraction_95_lo", Num(v.fraction_lo)},
        {"fraction_95_hi", Num(v.fraction_hi)}};
  }
  j["notes"] = c.notes;
  j["assumptions"] = {{"plant", c.assumptions.plant},
                      {"actuator", c.assumptions.actuator},
                      {"proved", c.assumptions.proved},
                      {"not_proved", c.assumptions.not_proved}};
  j["shard"] = {{"index", c.shard_index}, {"count", c.shard_count}, {"subtrees", c.subtrees}};
  j["wall_time_s"] = c.wall_time_s;
  j["git_revision"] = c.git_revision;
  return j;
}

Certificate CertificateFromJson(const json& j) {
  if (!j.is_object() || !j.contains("format") || j["format"] != kFormat) {
    throw std::invalid_argument(std::string("certificate field 'format': expected '") + kFormat +
                                "'");
  }
  Certificate c;
  c.holds = Get<bool>(j, "holds", "");
  c.radius_m = GetNum(j, "radius_m", "");
  const double alpha = GetNum(j, "alpha", "");
  c.statement = Get<std::string>(j, "statement", "");
  c.model = ModelFrom(At(j, "model", ""));
  c.filter = FilterFrom(At(j, "filter", ""));
  if (alpha != c.filter.alpha) {
    throw std::invalid_argument("certificate field 'alpha': expected the filter's α " +
                                std::to_string(c.filter.alpha) + ", got " + std::to_string(alpha));
  }
  c.region = RegionFrom(At(j, "region", ""));
  c.constants = ConstantsFrom(At(j, "constants", ""));
  SearchFrom(At(j, "search", ""), &c);
  const json& d = At(j, "decrease", "");
  c.filter_covers_remainder = Get<bool>(d, "filter_covers_remainder", "decrease.");
  c.invariant_ball_proved = Get<bool>(d, "invariant_ball_proved", "decrease.");
  {
    const json& r = At(j, "certified_region", "");
    if (r.contains("barrier_region_complete")) {
      c.barrier_region_complete = Get<bool>(r, "barrier_region_complete", "certified_region.");
    }
  }
  c.first_failure = FailureFrom(At(j, "first_failure", ""));
  c.runs_covered = Get<bool>(j, "runs_covered", "");
  c.runs = RunsFrom(At(j, "runs", ""));
  if (j.contains("rate")) {
    const json& r = At(j, "rate", "");
    c.rate.computed = true;
    c.rate.holds = Get<bool>(r, "holds", "rate.");
    c.rate.why_not = Get<std::string>(r, "why_not", "rate.");
    c.rate.target_m = GetNum(r, "target_m", "rate.");
    c.rate.from_error_m = GetNum(r, "from_error_m", "rate.");
    c.rate.steps = Get<long long>(r, "steps", "rate.");
    c.rate.t_cert_s = GetNum(r, "t_cert_s", "rate.");
    c.rate.measured_s = GetNum(r, "measured_s", "rate.");
  }
  if (j.contains("region_volume")) {
    const json& v = At(j, "region_volume", "");
    c.volume.samples = Get<long long>(v, "samples", "region_volume.");
    c.volume.seed = Get<std::uint64_t>(v, "seed", "region_volume.");
    c.volume.regular = Get<long long>(v, "regular", "region_volume.");
    c.volume.proved_regular = Get<long long>(v, "proved_regular", "region_volume.");
    c.volume.proved = Get<long long>(v, "proved", "region_volume.");
    c.volume.fraction = GetNum(v, "fraction", "region_volume.");
    c.volume.fraction_lo = GetNum(v, "fraction_95_lo", "region_volume.");
    c.volume.fraction_hi = GetNum(v, "fraction_95_hi", "region_volume.");
  }
  c.notes = Get<std::vector<std::string>>(j, "notes", "");
  if (j.contains("assumptions")) {
    const json& a = At(j, "assumptions", "");
    c.assumptions.plant = Get<std::string>(a, "plant", "assumptions.");
    c.assumptions.actuator = Get<std::string>(a, "actuator", "assumptions.");
    c.assumptions.proved = Get<std::vector<std::string>>(a, "proved", "assumptions.");
    c.assumptions.not_proved = Get<std::vector<std::string>>(a, "not_proved", "assumptions.");
  }
  const json& s = At(j, "shard", "");
  c.shard_index = Get<int>(s, "index", "shard.");
  c.shard_count = Get<int>(s, "count", "shard.");
  c.subtrees = Get<std::vector<int>>(s, "subtrees", "shard.");
  c.wall_time_s = GetNum(j, "wall_time_s", "");
  c.git_revision = Get<std::string>(j, "git_revision", "");
  BuildRegionIndex(&c);
  return c;
}

namespace {

std::string Str(double x) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", x);
  return b;
}

void Same(const std::string& field, double cert, double have) {
  if (!(cert == have)) {
    throw std::invalid_argument("certificate field '" + field + "': certificate has " + Str(cert) +
                                ", controller has " + Str(have));
  }
}

void SameText(const std::string& field, std::string_view cert, std::string_view have) {
  if (cert != have) {
    throw std::invalid_argument("certificate field '" + field + "': certificate has '" +
                                std::string(cert) + "', controller has '" + std::string(have) +
                                "'");
  }
}

template <typename M>
void SameMatrix(const std::string& field, const M& cert, const M& have) {
  for (int r = 0; r < cert.rows(); ++r) {
    for (int c = 0; c < cert.cols(); ++c) {
      Same(field + "." + std::to_string(r) + "." + std::to_string(c), cert(r, c), have(r, c));
    }
  }
}

void SameModel(const ur::UrModel& c, const ur::UrModel& m) {
  // A certificate encloses the nominal DH chain; a calibrated arm's kinematics differ from it.
  if (m.is_calibrated()) {
    throw std::invalid_argument(
        "robot.calibration: the certificate was proved for the nominal DH chain, not for this "
        "calibrated arm");
  }
  SameText("model.name", ur::ToString(c.type), ur::ToString(m.type));
  SameText("model.frame", ur::ToString(c.frame), ur::ToString(m.frame));
  for (int i = 0; i < kNumJoints; ++i) {
    const std::string w = "model.dh." + std::to_string(i) + ".";
    Same(w + "a_m", c.dh[i].a_m, m.dh[i].a_m);
    Same(w + "d_m", c.dh[i].d_m, m.dh[i].d_m);
    Same(w + "alpha_rad", c.dh[i].alpha_rad, m.dh[i].alpha_rad);
    Same(w + "theta_offset_rad", c.dh[i].theta_offset_rad, m.dh[i].theta_offset_rad);
  }
  SameMatrix("model.T_flange_tool", c.T_flange_tool, m.T_flange_tool);
}

}  // namespace

void CheckCompatible(const Certificate& c, const ur::UrModel& model, double sample_time_s,
                     const Matrix3d& Q, const Vector6d& qd_max_rad_s,
                     const controller::LyapunovFilterConstants& filter) {
  if (!c.holds) {
    throw std::invalid_argument("certificate field 'holds': the certificate does not hold");
  }
  if (c.shard_count != 1) {
    throw std::invalid_argument("certificate field 'shard.count': a shard (" +
                                std::to_string(c.shard_count) +
                                " shards), not a whole certificate: merge with certify-merge");
  }
  SameModel(c.model, model);
  Same("filter.sample_time_s", c.filter.sample_time_s, sample_time_s);
  SameMatrix("filter.Q", c.filter.Q, Q);
  SameMatrix("filter.qd_max_rad_s", c.filter.qd_max_rad_s, qd_max_rad_s);
  const controller::LyapunovFilterConstants& a = c.filter;
  const controller::LyapunovFilterConstants& b = filter;
  Same("filter.sample_time_s", a.sample_time_s, b.sample_time_s);
  SameMatrix("filter.Q", a.Q, b.Q);
  SameMatrix("filter.L", a.L, b.L);
  Same("filter.lambda_min_Q", a.lambda_min_Q, b.lambda_min_Q);
  Same("filter.lambda_max_Q", a.lambda_max_Q, b.lambda_max_Q);
  Same("filter.H_m", a.H_m, b.H_m);
  Same("filter.c", a.c, b.c);
  Same("filter.alpha", a.alpha, b.alpha);
  Same("filter.decrease_step", a.decrease_step, b.decrease_step);
  Same("filter.ball_radius_m", a.ball_radius_m, b.ball_radius_m);
  Same("filter.b_floor", a.b_floor, b.b_floor);
  Same("filter.margin_rel", a.margin_rel, b.margin_rel);
  Same("filter.margin_abs", a.margin_abs, b.margin_abs);
  SameMatrix("filter.qd_max_rad_s", a.qd_max_rad_s, b.qd_max_rad_s);
  // The actuator the certificate assumes: the controller refuses another.
  SameText("filter.actuator", a.actuator, b.actuator);
  Same("filter.quantum_rad_s", a.quantum_rad_s, b.quantum_rad_s);
  Same("filter.residual_bound_rad", a.residual_bound_rad, b.residual_bound_rad);
  Same("filter.jacobian_bound", a.jacobian_bound, b.jacobian_bound);
  Same("filter.ramp_accel_rad_s2", a.ramp_accel_rad_s2, b.ramp_accel_rad_s2);
  Same("filter.rate_step_rad_s", a.rate_step_rad_s, b.rate_step_rad_s);
  Same("filter.speed_margin_rad_s", a.speed_margin_rad_s, b.speed_margin_rad_s);
  Same("filter.margin_actuator", a.margin_actuator, b.margin_actuator);
  Same("filter.latency_periods", a.latency_periods, b.latency_periods);
  // The singularity barrier: a certificate made without it does not speak for a filter with it
  // (its region is not complete for {h ≥ h_min}), nor the other way round.
  Same("filter.barrier", a.barrier ? 1.0 : 0.0, b.barrier ? 1.0 : 0.0);
  Same("filter.barrier.h_min", a.barrier_h_min, b.barrier_h_min);
  Same("filter.barrier.gamma", a.barrier_gamma, b.barrier_gamma);
  Same("filter.barrier.hessian_bound", a.barrier_hessian_bound, b.barrier_hessian_bound);
  Same("filter.barrier.margin_abs", a.barrier_margin_abs, b.barrier_margin_abs);
  Same("filter.barrier.margin_rel", a.barrier_margin_rel, b.barrier_margin_rel);
}

}  // namespace lyapac::lyapunov

namespace lyapac::lyapunov {

std::string_view ToString(RegionStatus s) {
  switch (s) {
    case RegionStatus::kInside:
      return "inside";
    case RegionStatus::kJointBox:
      return "joint_box";
    case RegionStatus::kUnprovedLeaf:
      return "unproved_leaf";
    case RegionStatus::kBelowBarrier:
      return "below_barrier";
    case RegionStatus::kErrorMax:
      return "error_max";
    case RegionStatus::kReferenceStep:
      return "reference_step";
  }
  return "unknown";
}

CertifiedRegion::CertifiedRegion(const Certificate& c)
    : branched_(c.branched_joints),
      lo_(c.region.q_min_rad),
      hi_(c.region.q_max_rad),
      error_max_m_(c.region.error_max_m),
      G_max_m_(c.region.G_max_m) {
  const JointLeaves& leaves = c.joint_leaves;
  if (leaves.status.size() != leaves.path.size()) {
    throw std::invalid_argument("certificate field 'search.joints.leaves.status': expected " +
                                std::to_string(leaves.path.size()) + " codes, got " +
                                std::to_string(leaves.status.size()));
  }
  for (int j : branched_) {
    if (j < 0 || j >= kNumJoints) {
      throw std::invalid_argument(
          "certificate field 'search.joints.branched_joints': expected "
          "joint indices 0 … 5, got " +
          std::to_string(j));
    }
  }
  nodes_.emplace_back();
  for (std::size_t i = 0; i < leaves.path.size(); ++i) {
    const std::string where = "certificate field 'search.joints.leaves.path." + std::to_string(i);
    std::int32_t n = 0;
    for (char ch : leaves.path[i]) {
      if (ch != '0' && ch != '1') throw std::invalid_argument(where + "': expected '0' or '1'");
      if (nodes_[n].status != 0) throw std::invalid_argument(where + "': below another leaf");
      const int side = ch - '0';
      if (nodes_[n].child[side] < 0) {
        nodes_[n].child[side] = static_cast<std::int32_t>(nodes_.size());
        nodes_.emplace_back();
      }
      n = nodes_[n].child[side];
    }
    if (nodes_[n].status != 0 || nodes_[n].child[0] >= 0 || nodes_[n].child[1] >= 0) {
      throw std::invalid_argument(where + "': not prefix-free");
    }
    nodes_[n].status = leaves.status[i];
    LeafStatusFromChar(nodes_[n].status);  // throws on an unknown code
    ++num_leaves_;
    if (nodes_[n].status == ToChar(LeafStatus::kProved)) ++num_proved_;
  }
}

RegionStatus CertifiedRegion::CheckJoints(const Vector6d& q) const {
  Vector6d lo = lo_, hi = hi_;
  for (int j : branched_) {
    if (!(q[j] >= lo[j] && q[j] <= hi[j])) return RegionStatus::kJointBox;
  }
  std::int32_t n = 0;
  while (nodes_[n].status == 0) {
    // The split of certify::SplitBox, and its tie rule: a q on the cut goes where certify sent
    // the run's seeds and where InCertifiedRegion looks (lyapunov/bisection.h; with q[d] <=
    // mid here, a start exactly on a cut, such as ur5e-500hz's −π/2 in a [−2π, 2π] box, was
    // checked against the neighbouring, unrefined leaf).
    const int d = WidestBranchedDimension(branched_, [&](int j) { return hi[j] - lo[j]; });
    const double mid = BisectionPoint(lo[d], hi[d]);
    const int side = GoesToLowerHalf(q[d], mid) ? 0 : 1;
    if (side == 0) {
      hi[d] = mid;
    } else {
      lo[d] = mid;
    }
    n = nodes_[n].child[side];
    if (n < 0) return RegionStatus::kUnprovedLeaf;  // not covered by any leaf
  }
  if (nodes_[n].status == ToChar(LeafStatus::kProved)) return RegionStatus::kInside;
  return nodes_[n].status == ToChar(LeafStatus::kBelowBarrier) ? RegionStatus::kBelowBarrier
                                                               : RegionStatus::kUnprovedLeaf;
}

RegionStatus CertifiedRegion::Check(const Vector6d& q, double error_norm_m,
                                    double reference_step_m) const {
  const RegionStatus joints = CheckJoints(q);
  if (joints != RegionStatus::kInside) return joints;
  if (!(error_norm_m <= error_max_m_)) return RegionStatus::kErrorMax;
  if (std::isfinite(G_max_m_) && !(reference_step_m <= G_max_m_)) {
    return RegionStatus::kReferenceStep;
  }
  return RegionStatus::kInside;
}

bool RegionSpec::IsValid(const ur::UrModel& model, std::string* why) const {
  auto fail = [why](std::string m) {
    if (why) *why = std::move(m);
    return false;
  };
  for (int i = 0; i < kNumJoints; ++i) {
    const std::string field = "certificate.joint_box_rad[" + std::to_string(i) + "]";
    if (!std::isfinite(q_min_rad[i]) || !std::isfinite(q_max_rad[i]) ||
        !(q_min_rad[i] < q_max_rad[i])) {
      return fail(field + ": expected finite [lo, hi] with lo < hi");
    }
    if (q_min_rad[i] < model.q_min_rad[i] || q_max_rad[i] > model.q_max_rad[i]) {
      return fail(field + ": expected a box inside the joint limits [" +
                  std::to_string(model.q_min_rad[i]) + ", " + std::to_string(model.q_max_rad[i]) +
                  "]");
    }
  }
  if (!(sigma_min_m > 0.0) || !std::isfinite(sigma_min_m))
    return fail("certificate.sigma_min_m: expected a finite value > 0");
  if (!(error_max_m > 0.0) || !std::isfinite(error_max_m))
    return fail("certificate.error_max_m: expected a finite value > 0");
  return true;
}

namespace {

// What the arm is assumed to do with a command (CertificateAssumptions::actuator).
std::string ActuatorAssumption(const controller::LyapunovFilterConstants& filter) {
  std::string out;
  if (filter.actuator == "exact") {
    out =
        "exact: the joints execute the filter's command u exactly over the whole period — no "
        "rounding of the command sent, no acceleration ramp, no latency, no velocity tracking "
        "error, no jitter or missed periods, no speed scaling";
  } else if (filter.ramp_accel_rad_s2 > 0.0) {
    char w[1024];  // the sentence is ~600 characters
    std::snprintf(w, sizeof w,
                  "%s: the command is sent on a grid of %.3g rad/s, speedj ramps all joints "
                  "together from the last command at a = %.6g rad/s^2, and the joints move by "
                  "T v + w, v the ramp's average over the period for the command sent (the "
                  "filter chooses v within u(k-1) +- %.6g rad/s and the limits less %.6g rad/s, "
                  "and the decrease holds for the v of the rounded command), |w_j| <= %.6g rad "
                  "per period (tracking, noise and jitter of the model), at speed "
                  "scaling 1; the robot loop's monitor checks the residual against T v and the "
                  "scaling at every step",
                  filter.actuator.c_str(), filter.quantum_rad_s, filter.ramp_accel_rad_s2,
                  filter.rate_step_rad_s, filter.speed_margin_rad_s, filter.residual_bound_rad);
    out = w;
  } else {
    char w[1024];  // the sentence is ~440 characters
    std::snprintf(w, sizeof w,
                  "%s: the command is sent on a grid of %.3g rad/s (the filter rounds it and "
                  "the decrease holds for the value sent), and the joints move by T u + w with "
                  "|w_j| <= %.6g rad per period (speedj's ramp, tracking, noise and "
                  "jitter of the model at the command's rate limit), at speed scaling 1; the "
                  "robot loop's monitor checks the residual and the scaling at every step",
                  filter.actuator.c_str(), filter.quantum_rad_s, filter.residual_bound_rad);
    out = w;
  }
  if (filter.actuator != "exact") {
    // W is the residual against the command acting in the period; latency is predicted.
    if (filter.latency_periods > 0) {
      out += "; a command acts " + std::to_string(filter.latency_periods) +
             " period(s) after it is written, and the filter computes it for the state "
             "predicted that far ahead with the commands in flight (the region is "
             "checked on the predicted state, the residual against the command acting)";
    } else {
      out += "; a command acts in the period after it is written (no latency)";
    }
  }
  return out;
}

}  // namespace

CertificateAssumptions AssumptionsOf(const ur::UrModel& model,
                                     const controller::LyapunovFilterConstants& filter,
                                     bool sampled_reference_bound) {
  char T[64];
  std::snprintf(T, sizeof T, "%.17g", filter.sample_time_s);
  CertificateAssumptions a;
  a.plant =
      "kinematic: q(k+1) = q(k) + T u(k) (u behind speedj's ramp: its average, see the "
      "actuator) with T = " +
      std::string(T) +
      " s, and the tool position is the forward kinematics of the nominal DH chain of " +
      std::string(ur::ToString(model.type)) + " (its doubles taken as exact reals)";
  a.actuator = ActuatorAssumption(filter);
  a.proved = {
      "(P0) every constant bounded rigorously, with outward rounding",
      "(P1) σ_min(J_pos) ≥ s on every proved leaf (the certified region is their union)",
      "(P2) at every state of the region with ρ_b ≤ ‖e‖ ≤ E and ‖G‖ ≤ G_max, a command within "
      "the speed limits meets the filter's constraint g ≤ 0",
      "(P3) any command with g ≤ 0 makes V(e(k+1)) < V(e(k)) on the plant above, for any actor "
      "output"};
  a.not_proved = {
      "one step only: that q(k+1) stays in the region (runs reports the scenario's run against "
      "it, not proved)",
      "the floating-point evaluation of the filter (covered by its margins, argued in "
      "controller/lyapunov_filter.h, not re-proved) and the accuracy of its box QP solver "
      "(tested, not proved)",
      "an arm that does otherwise than the actuator above (a larger residual, another speed "
      "scaling) is outside the statement: the monitor trips `actuator` there",
      "the robot loop's timing: one command per robot period, acting from the tick after its "
      "package (d periods later behind a latency); the periods a late command acts in, and a "
      "restart from rest after a gap of speedj's t, are outside the statement (run-ur marks "
      "them off the schedule, does not difference them, and trips `actuator` after 50 in a "
      "row)",
      "calibrated kinematics (certify refuses a calibrated model)"};
  if (filter.barrier) {
    char h[96];
    std::snprintf(h, sizeof h, "%.17g", filter.barrier_h_min);
    a.proved.push_back(
        "(P1) with the filter's singularity barrier: every leaf is proved or has h = "
        "1/tr((J_pos J_posᵀ)⁻¹) < h_min = " +
        std::string(h) +
        " proved (h_min > s², so {h ≥ h_min} ⊂ {σ_min ≥ s}): every q of the joint box with "
        "h(q) ≥ h_min lies in the region");
    a.not_proved.push_back(
        "that the barrier keeps h ≥ h_min from step to step: the filter's barrier constraint "
        "gives it when K = hessian_bound bounds ‖D²h‖ along each step and the actuator stays in "
        "W; K is not proved over the region (the filter takes it as given), and the barrier "
        "may conflict with the decrease (the filter flags it)");
  }
  if (sampled_reference_bound) {
    a.not_proved.push_back(
        "G_max was sampled on the reference's steps (not an ellipse): valid on that grid only");
  }
  return a;
}

}  // namespace lyapac::lyapunov
