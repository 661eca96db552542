#include "scenarios/scenario.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <span>
#include <sstream>
#include <stdexcept>
#include <string_view>

#include "controller/certified.h"
#include "controller/registry.h"
#include "controller/simulation.h"
#include "lyapac_data_dir.h"
#include "scenarios/calibration_file.h"
#include "scenarios/weights_file.h"
#include "ur/actuator.h"
#include "ur/calibration.h"

namespace lyapac::scenarios {

namespace {

using controller::FeedForwardRule;

// Control bytes (a NUL in a key, found by the scenario fuzzer) written as \xNN: what() is a C
// string, and a NUL would cut the message short (to nothing, for a key at the top level).
std::string Printable(const std::string& text) {
  std::string out;
  for (const char c : text) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7f) {
      static constexpr char kHex[] = "0123456789abcdef";
      out += "\\x";
      out += kHex[u >> 4];
      out += kHex[u & 15];
    } else {
      out += c;
    }
  }
  return out;
}

[[noreturn]] void Fail(const std::string& field, const std::string& msg) {
  throw std::invalid_argument(Printable(field + ": " + msg));
}

std::string Describe(const YAML::Node& n) {
  if (!n || n.IsNull()) return "nothing";
  if (n.IsScalar()) return "'" + n.Scalar() + "'";
  if (n.IsSequence()) return "a list of " + std::to_string(n.size());
  return "a map";
}

// The shortest decimal that reads back as x (0 -> "0", 2.5 -> "2.5", 1.6e125 -> "1.6e+125").
std::string Shortest(double x) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

std::string Join(const std::string& a, const std::string& b) { return a.empty() ? b : a + "." + b; }

void CheckKeys(const YAML::Node& map, const std::string& where,
               const std::vector<std::string>& allowed) {
  if (!map) return;
  if (!map.IsMap())
    Fail(where.empty() ? "scenario" : where, "expected a map, got " + Describe(map));
  for (const auto& kv : map) {
    const std::string key = kv.first.as<std::string>();
    if (std::find(allowed.begin(), allowed.end(), key) != allowed.end()) continue;
    std::string list;
    for (const std::string& a : allowed) list += (list.empty() ? "" : ", ") + a;
    Fail(Join(where, key), "unknown key (expected one of: " + list + ")");
  }
}

double ToDouble(const YAML::Node& n, const std::string& field) {
  if (!n.IsScalar()) Fail(field, "expected a number, got " + Describe(n));
  double v = 0.0;
  try {
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    Fail(field, "expected a number, got " + Describe(n));
  }
  if (!std::isfinite(v)) Fail(field, "expected a finite number, got " + n.Scalar());
  return v;
}

double GetDouble(const YAML::Node& parent, const char* key, const std::string& where, double def) {
  const YAML::Node n = parent ? parent[key] : YAML::Node();
  if (!n) return def;
  return ToDouble(n, Join(where, key));
}

std::string GetString(const YAML::Node& parent, const char* key, const std::string& where,
                      const std::string& def) {
  const YAML::Node n = parent ? parent[key] : YAML::Node();
  if (!n) return def;
  if (!n.IsScalar()) Fail(Join(where, key), "expected a string, got " + Describe(n));
  return n.Scalar();
}

template <int N>
Eigen::Matrix<double, N, 1> GetVector(const YAML::Node& parent, const char* key,
                                      const std::string& where,
                                      const Eigen::Matrix<double, N, 1>& def) {
  const YAML::Node n = parent ? parent[key] : YAML::Node();
  if (!n) return def;
  const std::string field = Join(where, key);
  if (!n.IsSequence() || n.size() != N) {
    Fail(field, "expected " + std::to_string(N) + " values, got " + Describe(n));
  }
  Eigen::Matrix<double, N, 1> v;
  for (int i = 0; i < N; ++i) v[i] = ToDouble(n[i], field + "[" + std::to_string(i) + "]");
  return v;
}

/// Weight matrix: a scalar s (s·I), N values (diagonal) or N rows of N values (full).
template <int N>
Eigen::Matrix<double, N, N> GetWeight(const YAML::Node& parent, const char* key,
                                      const std::string& where,
                                      const Eigen::Matrix<double, N, N>& def) {
  const YAML::Node n = parent ? parent[key] : YAML::Node();
  if (!n) return def;
  const std::string field = Join(where, key);
  using M = Eigen::Matrix<double, N, N>;
  if (n.IsScalar()) return ToDouble(n, field) * M::Identity();
  const std::string expected = "expected a scalar, " + std::to_string(N) + " diagonal values or " +
                               std::to_string(N) + " rows of " + std::to_string(N) + " values";
  if (!n.IsSequence() || n.size() != N) Fail(field, expected + ", got " + Describe(n));
  M A = M::Zero();
  if (n[0].IsScalar()) {
    for (int i = 0; i < N; ++i) A(i, i) = ToDouble(n[i], field + "[" + std::to_string(i) + "]");
    return A;
  }
  for (int i = 0; i < N; ++i) {
    const YAML::Node row = n[i];
    if (!row.IsSequence() || row.size() != N) {
      Fail(field + "[" + std::to_string(i) + "]", expected + ", got " + Describe(row));
    }
    for (int j = 0; j < N; ++j) {
      A(i, j) = ToDouble(row[j], field + "[" + std::to_string(i) + "][" + std::to_string(j) + "]");
    }
  }
  return A;
}

template <typename F>
auto Named(const std::string& field, F&& f) {
  try {
    return f();
  } catch (const std::invalid_argument& e) {
    // Re-label enum parse errors with the full field path.
    std::string msg = e.what();
    const auto colon = msg.find(": ");
    throw std::invalid_argument(field +
                                (colon == std::string::npos ? ": " + msg : msg.substr(colon)));
  }
}

YAML::Node ParseYamlValue(const std::string& text, const std::string& what) {
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument(what + ": malformed YAML: " + e.msg);
  }
}

void ApplyOverride(YAML::Node root, const Override& ov) {
  YAML::Node cur;
  cur.reset(root);
  std::string where;
  for (size_t i = 0; i < ov.path.size(); ++i) {
    const std::string& seg = ov.path[i];
    where = Join(where, seg);
    const bool last = i + 1 == ov.path.size();
    YAML::Node next;
    if (cur.IsSequence()) {
      char* end = nullptr;
      const long idx = std::strtol(seg.c_str(), &end, 10);
      if (end == seg.c_str() || *end != '\0' || idx < 0 || static_cast<size_t>(idx) >= cur.size()) {
        Fail("--set " + where, "expected an index below " + std::to_string(cur.size()));
      }
      if (last) {
        cur[static_cast<size_t>(idx)] = ParseYamlValue(ov.value, "--set " + where);
        return;
      }
      next.reset(cur[static_cast<size_t>(idx)]);
    } else {
      if (cur.IsScalar()) Fail("--set " + where, "parent is a scalar, not a map");
      if (last) {
        cur[seg] = ParseYamlValue(ov.value, "--set " + where);
        return;
      }
      if (!cur[seg]) cur[seg] = YAML::Node(YAML::NodeType::Map);
      next.reset(cur[seg]);
    }
    cur.reset(next);
  }
}

bool KnownController(const std::string& name) { return controller::FindController(name); }

std::string ControllerList() { return controller::ControllerNameList(", "); }

// Top-level scalars: name, description, seed, duration_s, sample_time_s, verify_samples.
void ReadRun(const YAML::Node& root, Scenario* s) {
  s->name = GetString(root, "name", "", "unnamed");
  s->description = GetString(root, "description", "", "");
  if (const YAML::Node n = root["seed"]) {
    try {
      s->seed = n.as<std::uint64_t>();
    } catch (const YAML::Exception&) {
      Fail("seed", "expected a non-negative integer, got " + Describe(n));
    }
  }
  s->duration_s = GetDouble(root, "duration_s", "", 20.0);
  s->common.sample_time_s = GetDouble(root, "sample_time_s", "", 0.002);
  // The field is an int: a value above INT_MAX would make the conversion below undefined (it
  // had accepted up to 1e12).
  const double v = GetDouble(root, "verify_samples", "", 100000);
  constexpr int kMaxSamples = std::numeric_limits<int>::max();
  if (v < 1 || v != std::floor(v) || v > kMaxSamples) {
    Fail("verify_samples",
         "expected an integer in 1.." + std::to_string(kMaxSamples) + ", got " + Shortest(v));
  }
  s->verify_samples = static_cast<int>(v);
}

// robot: model, frame, calibration, speed_limit_mode. A relative calibration path resolves
// against base_dir and is kept absolute, so the resolved config in a run directory still finds it.
void ReadRobot(const YAML::Node& robot, const std::string& base_dir, Scenario* s) {
  CheckKeys(robot, "robot", {"model", "frame", "calibration", "speed_limit_mode"});
  const auto type = ur::ModelTypeFromString(GetString(robot, "model", "robot", "ur10"));
  const auto frame = ur::BaseFrameFromString(GetString(robot, "frame", "robot", "base"));
  s->model = ur::MakeModel(type, frame);
  const std::string calibration = GetString(robot, "calibration", "robot", "");
  if (!calibration.empty()) {
    const std::filesystem::path path =
        std::filesystem::absolute(std::filesystem::path(base_dir) / calibration).lexically_normal();
    s->model = ur::ApplyCalibration(s->model, LoadCalibrationFile(path.string()));
  }
  s->common.speed_limit_mode =
      controller::SpeedLimitModeFromString(GetString(robot, "speed_limit_mode", "robot", "clamp"));
}

// plant: what the command goes through to the joints (ur/actuator.h presets).
void ReadPlant(const YAML::Node& plant, Scenario* s) {
  CheckKeys(plant, "plant", {"actuator"});
  const std::string name = plant ? GetString(plant, "actuator", "plant", "exact") : "exact";
  s->actuator = ur::ActuatorPreset(name);
}

// reference: the trajectory; a relative csv_path resolves against base_dir.
void ReadReference(const YAML::Node& ref, const std::string& base_dir,
                   controller::TrajectoryOptions* r) {
  CheckKeys(ref, "reference",
            {"type", "center_m", "axis_sin_m", "axis_cos_m", "angular_speed_rad_s", "phase_rad",
             "radius_m", "normal", "start_m", "end_m", "line_duration_s", "csv_path"});
  r->type = controller::TrajectoryTypeFromString(GetString(ref, "type", "reference", "ellipse"));
  r->center_m = GetVector<3>(ref, "center_m", "reference", r->center_m);
  r->axis_sin_m = GetVector<3>(ref, "axis_sin_m", "reference", r->axis_sin_m);
  r->axis_cos_m = GetVector<3>(ref, "axis_cos_m", "reference", r->axis_cos_m);
  r->angular_speed_rad_s =
      GetDouble(ref, "angular_speed_rad_s", "reference", r->angular_speed_rad_s);
  r->phase_rad = GetDouble(ref, "phase_rad", "reference", r->phase_rad);
  r->radius_m = GetDouble(ref, "radius_m", "reference", r->radius_m);
  r->normal = GetVector<3>(ref, "normal", "reference", r->normal);
  r->start_m = GetVector<3>(ref, "start_m", "reference", r->start_m);
  r->end_m = GetVector<3>(ref, "end_m", "reference", r->end_m);
  r->line_duration_s = GetDouble(ref, "line_duration_s", "reference", r->line_duration_s);
  r->csv_path = GetString(ref, "csv_path", "reference", "");
  if (!r->csv_path.empty() && std::filesystem::path(r->csv_path).is_relative()) {
    r->csv_path = (std::filesystem::path(base_dir) / r->csv_path).lexically_normal().string();
  }
}

// feedforward, controller, controllers.
void ReadControllerChoice(const YAML::Node& root, Scenario* s) {
  s->feedforward = Named("feedforward", [&] {
    return controller::FeedForwardRuleFromString(
        GetString(root, "feedforward", "", "jacobian_pinv"));
  });
  s->controller = GetString(root, "controller", "", "ac");
  if (const YAML::Node c = root["controllers"]) {
    if (!c.IsSequence() || c.size() == 0)
      Fail("controllers", "expected a non-empty list of names, got " + Describe(c));
    s->controllers.clear();
    for (size_t i = 0; i < c.size(); ++i) {
      if (!c[i].IsScalar()) Fail("controllers[" + std::to_string(i) + "]", "expected a name");
      s->controllers.push_back(c[i].Scalar());
    }
  }
}

// The reader of a controller options section (controller/options.h): the keys present in the
// YAML map set their fields, each checked and named "section.key" on a bad value.
class SectionReader final : public controller::OptionsArchive {
 public:
  SectionReader(const YAML::Node& map, std::string section)
      : map_(map), section_(std::move(section)) {}

  void Number(std::string_view key, double* value) override {
    if (const YAML::Node n = Get(key)) *value = ToDouble(n, Field(key));
  }
  // The value is read and printed as a double: converting an out-of-range double to an integer
  // is undefined (the scenario fuzzer found hidden_units: 1.6e125 doing that).
  void Integer(std::string_view key, int* value, int min, int max) override {
    const YAML::Node n = Get(key);
    if (!n) return;
    const double v = ToDouble(n, Field(key));
    if (v != std::floor(v)) Fail(Field(key), "expected an integer, got " + Shortest(v));
    if (v < min || v > max) {
      Fail(Field(key),
           "expected " + std::to_string(min) + ".." + std::to_string(max) + ", got " + Shortest(v));
    }
    *value = static_cast<int>(v);
  }
  void Flag(std::string_view key, bool* value) override {
    const YAML::Node n = Get(key);
    if (!n) return;
    try {
      *value = n.as<bool>();
    } catch (const YAML::Exception&) {
      Fail(Field(key), "expected true or false, got " + Describe(n));
    }
  }
  void Numbers(std::string_view key, std::span<double> value) override {
    const YAML::Node n = Get(key);
    if (!n) return;
    const std::string field = Field(key);
    if (!n.IsSequence() || n.size() != value.size()) {
      Fail(field, "expected " + std::to_string(value.size()) + " values, got " + Describe(n));
    }
    for (std::size_t i = 0; i < value.size(); ++i)
      value[i] = ToDouble(n[i], field + "[" + std::to_string(i) + "]");
  }
  bool Text(std::string_view key, std::string* value) override {
    const YAML::Node n = Get(key);
    if (!n) return false;
    if (!n.IsScalar()) Fail(Field(key), "expected a string, got " + Describe(n));
    *value = n.Scalar();
    return true;
  }
  std::string Field(std::string_view key) const override {
    return section_ + "." + std::string(key);
  }

 private:
  YAML::Node Get(std::string_view key) const {
    return map_ ? map_[std::string(key)] : YAML::Node();
  }
  YAML::Node map_;
  std::string section_;
};

// The keys a section visits, in order (for the unknown-key check).
class SectionKeys final : public controller::OptionsArchive {
 public:
  void Number(std::string_view key, double*) override { Add(key); }
  void Integer(std::string_view key, int*, int, int) override { Add(key); }
  void Flag(std::string_view key, bool*) override { Add(key); }
  void Numbers(std::string_view key, std::span<double>) override { Add(key); }
  bool Text(std::string_view key, std::string*) override {
    Add(key);
    return false;
  }
  std::string Field(std::string_view key) const override { return std::string(key); }
  const std::vector<std::string>& keys() const { return keys_; }

 private:
  void Add(std::string_view key) { keys_.emplace_back(key); }
  std::vector<std::string> keys_;
};

// Every registered controller's section (controller/registry.h): its keys checked, its fields
// read over the defaults.
void ReadControllerSections(const YAML::Node& root, controller::ControllerOptions* options) {
  for (std::size_t i = 0; i < options->size(); ++i) {
    const std::string name(options->name(i));
    const YAML::Node n = root[name];
    std::unique_ptr<controller::OptionsSection> copy = options->section(i).Clone();
    SectionKeys keys;
    copy->Visit(&keys);
    CheckKeys(n, name, keys.keys());
    if (!n) continue;
    SectionReader reader(n, name);
    options->section(i).Visit(&reader);
  }
}

// certificate: the region `lyapac certify` proves over; the joint box defaults to the limits.
void ReadCertificateRegion(const YAML::Node& n, Scenario* s) {
  CheckKeys(n, "certificate", {"joint_box_rad", "sigma_min_m", "error_max_m"});
  s->certificate.q_min_rad = s->model.q_min_rad;
  s->certificate.q_max_rad = s->model.q_max_rad;
  if (!n) return;
  if (const YAML::Node box = n["joint_box_rad"]) {
    if (!box.IsSequence() || box.size() != kNumJoints) {
      Fail("certificate.joint_box_rad", "expected 6 pairs [lo, hi], got " + Describe(box));
    }
    for (int i = 0; i < kNumJoints; ++i) {
      const std::string field = "certificate.joint_box_rad[" + std::to_string(i) + "]";
      const YAML::Node pair = box[i];
      if (!pair.IsSequence() || pair.size() != 2) Fail(field, "expected [lo, hi]");
      try {
        s->certificate.q_min_rad[i] = pair[0].as<double>();
        s->certificate.q_max_rad[i] = pair[1].as<double>();
      } catch (const YAML::Exception&) {
        Fail(field, "expected two numbers, got " + Describe(pair));
      }
    }
  }
  s->certificate.sigma_min_m =
      GetDouble(n, "sigma_min_m", "certificate", s->certificate.sigma_min_m);
  s->certificate.error_max_m =
      GetDouble(n, "error_max_m", "certificate", s->certificate.error_max_m);
}

// ac_certified.weights: the trained correction (scenarios/weights_file.h). A relative path
// resolves against base_dir and is kept absolute, as robot.calibration; weights trained for
// another model, sample time or reference phase are refused.
void ReadWeights(const std::string& base_dir, Scenario* s) {
  auto& o = s->options.Mutable<controller::CertifiedOptions>();
  o.correction.reset();
  if (o.weights.empty()) return;
  o.weights = std::filesystem::absolute(std::filesystem::path(base_dir) / o.weights)
                  .lexically_normal()
                  .string();
  controller::TrainedCorrection c = LoadWeightsFile(o.weights);
  CheckWeightsMatch(c, *s);  // Validate checks it again; here the message comes first
  o.correction = std::make_shared<const controller::TrainedCorrection>(std::move(c));
}

Scenario FromYaml(const YAML::Node& root, const std::string& base_dir) {
  std::vector<std::string> keys = {"name",       "description",   "seed",
                                   "duration_s", "sample_time_s", "verify_samples",
                                   "robot",      "plant",         "initial_joint_positions_rad",
                                   "reference",  "cost",          "feedforward",
                                   "controller", "controllers"};
  Scenario s;
  for (std::size_t i = 0; i < s.options.size(); ++i) keys.emplace_back(s.options.name(i));
  keys.emplace_back("certificate");
  CheckKeys(root, "", keys);
  ReadRun(root, &s);
  ReadRobot(root["robot"], base_dir, &s);
  ReadPlant(root["plant"], &s);
  s.q0 = GetVector<6>(root, "initial_joint_positions_rad", "", Vector6d::Zero());
  ReadReference(root["reference"], base_dir, &s.reference);
  const YAML::Node cost = root["cost"];
  CheckKeys(cost, "cost", {"Q", "R"});
  s.common.Q = GetWeight<3>(cost, "Q", "cost", s.common.Q);
  s.common.R = GetWeight<6>(cost, "R", "cost", s.common.R);
  ReadControllerChoice(root, &s);
  ReadControllerSections(root, &s.options);
  ReadWeights(base_dir, &s);
  ReadCertificateRegion(root["certificate"], &s);
  return s;
}

}  // namespace

const std::vector<std::string>& ControllerNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v;
    for (const auto& entry : controller::Controllers()) v.push_back(entry.name);
    return v;
  }();
  return names;
}

void Scenario::Validate() const {
  RunSpec::Validate();
  // Weights trained for another plant or reference phase (also after a caller changed T, as
  // run-ur does to the robot's period).
  if (const auto& c = options.Get<controller::CertifiedOptions>().correction) {
    CheckWeightsMatch(*c, *this);
  }
  std::string why;
  if (!certificate.IsValid(model, &why)) throw std::invalid_argument(why);
  if (!KnownController(controller)) {
    Fail("controller", "expected one of " + ControllerList() + ", got '" + controller + "'");
  }
  for (size_t i = 0; i < controllers.size(); ++i) {
    if (!KnownController(controllers[i])) {
      Fail("controllers[" + std::to_string(i) + "]",
           "expected one of " + ControllerList() + ", got '" + controllers[i] + "'");
    }
  }
}

Override ParseOverride(const std::string& spec) {
  const auto eq = spec.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw std::invalid_argument("--set: expected key.path=value, got '" + spec + "'");
  }
  Override ov;
  ov.value = spec.substr(eq + 1);
  std::string key = spec.substr(0, eq);
  std::stringstream ss(key);
  std::string seg;
  while (std::getline(ss, seg, '.')) {
    if (seg.empty()) throw std::invalid_argument("--set: empty key segment in '" + key + "'");
    ov.path.push_back(seg);
  }
  return ov;
}

Scenario ParseScenario(const std::string& yaml_text, const std::vector<std::string>& overrides,
                       const std::string& base_dir) {
  YAML::Node root = ParseYamlValue(yaml_text, "scenario");
  if (!root || root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  if (!root.IsMap()) Fail("scenario", "expected a map at the top level, got " + Describe(root));
  for (const auto& spec : overrides) ApplyOverride(root, ParseOverride(spec));
  Scenario s;
  try {
    s = FromYaml(root, base_dir);
  } catch (const YAML::Exception& e) {
    // A node of a shape the reader does not expect (e.g. a key that is a sequence, found by
    // the scenario fuzzer: "&a*a []:"): a named error, never a yaml-cpp exception.
    throw std::invalid_argument("scenario: unexpected YAML structure at line " +
                                std::to_string(e.mark.line + 1) + ", column " +
                                std::to_string(e.mark.column + 1) + ": " + e.msg);
  }
  s.Validate();
  return s;
}

std::vector<std::string> ScenarioSearchPaths(const std::string& path) {
  namespace fs = std::filesystem;
  std::vector<std::string> out{path};
  const fs::path p(path);
  if (path.empty() || p.is_absolute()) return out;
  std::vector<fs::path> dirs;
  if (const char* env = std::getenv("LYAPAC_SCENARIO_DIR"); env && *env) dirs.emplace_back(env);
  dirs.emplace_back(LYAPAC_INSTALL_SCENARIO_DIR);
  dirs.emplace_back(LYAPAC_SOURCE_SCENARIO_DIR);
  for (const fs::path& d : dirs) {
    for (const fs::path& c : {d / p, d / p.filename()}) {
      const std::string s = c.lexically_normal().string();
      if (std::find(out.begin(), out.end(), s) == out.end()) out.push_back(s);
    }
  }
  return out;
}

std::string ResolveScenarioPath(const std::string& path) {
  const std::vector<std::string> candidates = ScenarioSearchPaths(path);
  std::string looked;
  for (const std::string& c : candidates) {
    std::error_code ec;
    if (std::filesystem::is_regular_file(c, ec)) return c;
    const std::string shown =
        c == path ? std::filesystem::absolute(c, ec).lexically_normal().string() : c;
    looked += (looked.empty() ? "" : ", ") + shown;
  }
  throw std::invalid_argument("scenario: cannot read '" + path + "' (looked in: " + looked +
                              "; set LYAPAC_SCENARIO_DIR to a directory of scenarios, or give "
                              "the file's path)");
}

Scenario LoadScenario(const std::string& given, const std::vector<std::string>& overrides) {
  const std::string path = ResolveScenarioPath(given);
  std::ifstream in(path);
  if (!in) throw std::invalid_argument("scenario: cannot read '" + path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw std::invalid_argument("scenario: cannot read '" + path + "'");
  const std::string dir = std::filesystem::path(path).parent_path().string();
  Scenario s = ParseScenario(ss.str(), overrides, dir.empty() ? "." : dir);
  s.source_path = path;
  return s;
}

namespace {
template <typename V>
void EmitVector(YAML::Emitter& out, const V& v) {
  out << YAML::Flow << YAML::BeginSeq;
  for (Eigen::Index i = 0; i < v.size(); ++i) out << v[i];
  out << YAML::EndSeq;
}
template <typename M>
void EmitMatrix(YAML::Emitter& out, const M& m) {
  out << YAML::BeginSeq;
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    out << YAML::Flow << YAML::BeginSeq;
    for (Eigen::Index j = 0; j < m.cols(); ++j) out << m(i, j);
    out << YAML::EndSeq;
  }
  out << YAML::EndSeq;
}
}  // namespace

namespace {

void EmitRobot(YAML::Emitter& out, const Scenario& s) {
  out << YAML::Key << "robot" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "model" << YAML::Value << std::string(ur::ToString(s.model.type));
  out << YAML::Key << "frame" << YAML::Value << std::string(ur::ToString(s.model.frame));
  if (s.model.calibration) {
    out << YAML::Key << "calibration" << YAML::Value << s.model.calibration->source;
  }
  out << YAML::Key << "speed_limit_mode" << YAML::Value
      << std::string(controller::ToString(s.common.speed_limit_mode));
  out << YAML::EndMap;
}

void EmitReference(YAML::Emitter& out, const controller::TrajectoryOptions& r) {
  out << YAML::Key << "reference" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "type" << YAML::Value << std::string(controller::ToString(r.type));
  out << YAML::Key << "center_m" << YAML::Value;
  EmitVector(out, r.center_m);
  out << YAML::Key << "axis_sin_m" << YAML::Value;
  EmitVector(out, r.axis_sin_m);
  out << YAML::Key << "axis_cos_m" << YAML::Value;
  EmitVector(out, r.axis_cos_m);
  out << YAML::Key << "angular_speed_rad_s" << YAML::Value << r.angular_speed_rad_s;
  out << YAML::Key << "phase_rad" << YAML::Value << r.phase_rad;
  out << YAML::Key << "radius_m" << YAML::Value << r.radius_m;
  out << YAML::Key << "normal" << YAML::Value;
  EmitVector(out, r.normal);
  out << YAML::Key << "start_m" << YAML::Value;
  EmitVector(out, r.start_m);
  out << YAML::Key << "end_m" << YAML::Value;
  EmitVector(out, r.end_m);
  out << YAML::Key << "line_duration_s" << YAML::Value << r.line_duration_s;
  out << YAML::Key << "csv_path" << YAML::Value << r.csv_path;
  out << YAML::EndMap;
}

void EmitCost(YAML::Emitter& out, const controller::CommonOptions& c) {
  out << YAML::Key << "cost" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "Q" << YAML::Value;
  EmitMatrix(out, c.Q);
  out << YAML::Key << "R" << YAML::Value;
  EmitMatrix(out, c.R);
  out << YAML::EndMap;
}

// The writer of a controller options section (controller/options.h): every field, in the
// order its Visit lists them.
class SectionWriter final : public controller::OptionsArchive {
 public:
  explicit SectionWriter(YAML::Emitter* out) : out_(*out) {}
  void Number(std::string_view key, double* value) override {
    out_ << YAML::Key << std::string(key) << YAML::Value << *value;
  }
  void Integer(std::string_view key, int* value, int, int) override {
    out_ << YAML::Key << std::string(key) << YAML::Value << *value;
  }
  void Flag(std::string_view key, bool* value) override {
    out_ << YAML::Key << std::string(key) << YAML::Value << *value;
  }
  void Numbers(std::string_view key, std::span<double> value) override {
    out_ << YAML::Key << std::string(key) << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (const double v : value) out_ << v;
    out_ << YAML::EndSeq;
  }
  bool Text(std::string_view key, std::string* value) override {
    out_ << YAML::Key << std::string(key) << YAML::Value << *value;
    return false;
  }
  std::string Field(std::string_view key) const override { return std::string(key); }

 private:
  YAML::Emitter& out_;
};

void EmitControllerSections(YAML::Emitter& out, const Scenario& s) {
  for (std::size_t i = 0; i < s.options.size(); ++i) {
    out << YAML::Key << std::string(s.options.name(i)) << YAML::Value << YAML::BeginMap;
    std::unique_ptr<controller::OptionsSection> copy = s.options.section(i).Clone();
    SectionWriter writer(&out);
    copy->Visit(&writer);
    out << YAML::EndMap;
  }
}

void EmitCertificateRegion(YAML::Emitter& out, const Scenario& s) {
  out << YAML::Key << "certificate" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "joint_box_rad" << YAML::Value << YAML::BeginSeq;
  for (int i = 0; i < kNumJoints; ++i) {
    out << YAML::Flow << YAML::BeginSeq << s.certificate.q_min_rad[i] << s.certificate.q_max_rad[i]
        << YAML::EndSeq;
  }
  out << YAML::EndSeq;
  out << YAML::Key << "sigma_min_m" << YAML::Value << s.certificate.sigma_min_m;
  out << YAML::Key << "error_max_m" << YAML::Value << s.certificate.error_max_m;
  out << YAML::EndMap;
}

}  // namespace

std::string ToYaml(const Scenario& s) {
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << YAML::BeginMap;
  out << YAML::Key << "name" << YAML::Value << s.name;
  out << YAML::Key << "description" << YAML::Value << s.description;
  out << YAML::Key << "seed" << YAML::Value << s.seed;
  out << YAML::Key << "duration_s" << YAML::Value << s.duration_s;
  out << YAML::Key << "sample_time_s" << YAML::Value << s.common.sample_time_s;
  out << YAML::Key << "verify_samples" << YAML::Value << s.verify_samples;
  EmitRobot(out, s);
  out << YAML::Key << "plant" << YAML::Value << YAML::BeginMap << YAML::Key << "actuator"
      << YAML::Value << s.actuator.name << YAML::EndMap;
  out << YAML::Key << "initial_joint_positions_rad" << YAML::Value;
  EmitVector(out, s.q0);
  EmitReference(out, s.reference);
  EmitCost(out, s.common);
  out << YAML::Key << "feedforward" << YAML::Value
      << std::string(controller::ToString(s.feedforward));
  out << YAML::Key << "controller" << YAML::Value << s.controller;
  out << YAML::Key << "controllers" << YAML::Value << YAML::Flow << s.controllers;
  EmitControllerSections(out, s);
  EmitCertificateRegion(out, s);
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

}  // namespace lyapac::scenarios
