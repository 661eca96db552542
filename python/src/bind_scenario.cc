// lyapac.Scenario: the typed run spec (controller/spec.h, scenarios/scenario.h) with its
// reference, its controllers' option sections as dicts, and the YAML loader and writer.
#include <pybind11/stl.h>

#include <cmath>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "controller/certified.h"
#include "controller/options.h"
#include "controller/registry.h"
#include "python/src/bindings.h"
#include "scenarios/scenario.h"
#include "scenarios/weights_file.h"

namespace lyapac::python {

namespace {

using controller::OptionsArchive;
using controller::TrajectoryOptions;
using scenarios::Scenario;

// Writes every field of a section into a dict.
class DictWriter final : public OptionsArchive {
 public:
  explicit DictWriter(std::string section) : section_(std::move(section)) {}
  void Number(std::string_view key, double* v) override { dict[Key(key)] = *v; }
  void Integer(std::string_view key, int* v, int, int) override { dict[Key(key)] = *v; }
  void Flag(std::string_view key, bool* v) override { dict[Key(key)] = *v; }
  void Numbers(std::string_view key, std::span<double> v) override {
    dict[Key(key)] = std::vector<double>(v.begin(), v.end());
  }
  bool Text(std::string_view key, std::string* v) override {
    dict[Key(key)] = *v;
    return false;
  }
  std::string Field(std::string_view key) const override {
    return section_ + "." + std::string(key);
  }
  py::dict dict;

 private:
  static py::str Key(std::string_view key) { return py::str(std::string(key)); }
  std::string section_;
};

// Reads the fields a dict holds into a section; a bad value throws naming "section.key".
class DictReader final : public OptionsArchive {
 public:
  DictReader(std::string section, py::dict d) : section_(std::move(section)), dict_(std::move(d)) {}
  void Number(std::string_view key, double* v) override {
    if (py::handle h = Find(key)) *v = FiniteNumber(h, Field(key));
  }
  void Integer(std::string_view key, int* v, int min, int max) override {
    py::handle h = Find(key);
    if (!h) return;
    if (!py::isinstance<py::int_>(h) || py::isinstance<py::bool_>(h)) {
      throw std::invalid_argument(Field(key) + ": expected an integer, got " + Repr(h));
    }
    const long long x = h.cast<long long>();
    if (x < min || x > max) {
      throw std::invalid_argument(Field(key) + ": expected an integer in [" + std::to_string(min) +
                                  ", " + std::to_string(max) + "], got " + std::to_string(x));
    }
    *v = static_cast<int>(x);
  }
  void Flag(std::string_view key, bool* v) override {
    py::handle h = Find(key);
    if (!h) return;
    if (!py::isinstance<py::bool_>(h)) {
      throw std::invalid_argument(Field(key) + ": expected true or false, got " + Repr(h));
    }
    *v = h.cast<bool>();
  }
  void Numbers(std::string_view key, std::span<double> v) override {
    py::handle h = Find(key);
    if (!h) return;
    const DoubleArray a = ArrayArg(h, {static_cast<py::ssize_t>(v.size())}, Field(key));
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = a.data()[i];
  }
  bool Text(std::string_view key, std::string* v) override {
    py::handle h = Find(key);
    if (!h) return false;
    if (!py::isinstance<py::str>(h)) {
      throw std::invalid_argument(Field(key) + ": expected a name, got " + Repr(h));
    }
    *v = h.cast<std::string>();
    return true;
  }
  std::string Field(std::string_view key) const override {
    return section_ + "." + std::string(key);
  }
  /// Throws naming the first key of the dict that no field read.
  void CheckAllRead() const {
    for (auto [k, v] : dict_) {
      const std::string key = py::str(k);
      if (std::find(read_.begin(), read_.end(), key) == read_.end()) {
        throw std::invalid_argument(Field(key) + ": unknown option of section '" + section_ + "'");
      }
    }
  }

 private:
  static std::string Repr(py::handle h) { return py::repr(h); }
  static double FiniteNumber(py::handle h, const std::string& field) {
    if (py::isinstance<py::bool_>(h) ||
        !(py::isinstance<py::float_>(h) || py::isinstance<py::int_>(h) ||
          py::hasattr(h, "__float__"))) {
      throw std::invalid_argument(field + ": expected a finite number, got " + Repr(h));
    }
    const double x = h.cast<double>();
    if (!std::isfinite(x)) {
      throw std::invalid_argument(field + ": expected a finite number, got " + Repr(h));
    }
    return x;
  }
  py::handle Find(std::string_view key) {
    const std::string k(key);
    read_.push_back(k);
    if (!dict_.contains(k)) return py::handle();
    return dict_[py::str(k)];
  }
  std::string section_;
  py::dict dict_;
  std::vector<std::string> read_;
};

controller::OptionsSection& SectionOf(Scenario& s, const std::string& name) {
  controller::OptionsSection* sec = s.options.Find(name);
  if (sec == nullptr) {
    std::string known;
    for (std::size_t i = 0; i < s.options.size(); ++i) {
      known += (i ? ", " : "") + std::string(s.options.name(i));
    }
    throw std::invalid_argument("section: expected one of " + known + ", got '" + name + "'");
  }
  return *sec;
}

py::dict GetOptions(Scenario& s, const std::string& name) {
  DictWriter w(name);
  SectionOf(s, name).Visit(&w);
  return w.dict;
}

// Reads the dict into a copy of the section first, so a bad value changes nothing.
// ac_certified.weights: the file read and checked against the scenario (as the scenario reader
// does), before anything is changed; empty: no weights.
std::shared_ptr<const controller::TrainedCorrection> WeightsOf(const Scenario& s, py::handle v) {
  const std::string path = py::str(v).cast<std::string>();
  if (path.empty()) return nullptr;
  auto c = std::make_shared<controller::TrainedCorrection>(
      scenarios::LoadWeightsFile(std::filesystem::absolute(path).lexically_normal().string()));
  scenarios::CheckWeightsMatch(*c, s);
  return c;
}

void SetOptions(Scenario& s, const std::string& name, const py::dict& values) {
  controller::OptionsSection& sec = SectionOf(s, name);
  std::unique_ptr<controller::OptionsSection> trial = sec.Clone();
  const bool weights = name == "ac_certified" && values.contains("weights");
  std::shared_ptr<const controller::TrainedCorrection> correction;
  if (weights) {
    correction = WeightsOf(s, values["weights"]);
    static_cast<controller::OptionsSectionOf<controller::CertifiedOptions>&>(*trial)
        .options.correction = correction;
  }
  DictReader reader(name, values);
  trial->Visit(&reader);
  reader.CheckAllRead();
  std::string why;
  if (!trial->IsValid(&why)) throw std::invalid_argument(why);
  DictReader again(name, values);
  sec.Visit(&again);
  if (weights) {
    auto& o = s.options.Mutable<controller::CertifiedOptions>();
    o.correction = correction;
    o.weights = correction ? correction->source : std::string();
  }
}

template <typename C, typename T>
void Vector3Property(py::class_<C>& c, const char* name, Vector3d T::*member, const char* doc) {
  c.def_property(
      name, [member](const C& o) { return ToNumpy(o.*member); },
      [member, name](C& o, py::handle v) { o.*member = Vector3Arg(v, name); }, doc);
}

void RegisterReference(py::module_& m) {
  py::class_<TrajectoryOptions> c(m, "Reference",
                                  "The reference x_d(t) of a run (controller/trajectory.h): only "
                                  "the fields of its type are used. Metres, radians, seconds.");
  c.def(py::init<>())
      .def_property(
          "type",
          [](const TrajectoryOptions& o) { return std::string(controller::ToString(o.type)); },
          [](TrajectoryOptions& o, const std::string& t) {
            o.type = controller::TrajectoryTypeFromString(t);
          },
          "ellipse, circle, line or csv.")
      .def_readwrite("angular_speed_rad_s", &TrajectoryOptions::angular_speed_rad_s)
      .def_readwrite("phase_rad", &TrajectoryOptions::phase_rad)
      .def_readwrite("radius_m", &TrajectoryOptions::radius_m)
      .def_readwrite("line_duration_s", &TrajectoryOptions::line_duration_s)
      .def_readwrite("csv_path", &TrajectoryOptions::csv_path);
  Vector3Property(c, "center_m", &TrajectoryOptions::center_m, "Ellipse/circle centre [m].");
  Vector3Property(c, "axis_sin_m", &TrajectoryOptions::axis_sin_m, "Ellipse sin axis [m].");
  Vector3Property(c, "axis_cos_m", &TrajectoryOptions::axis_cos_m, "Ellipse cos axis [m].");
  Vector3Property(c, "normal", &TrajectoryOptions::normal, "Circle normal.");
  Vector3Property(c, "start_m", &TrajectoryOptions::start_m, "Line start [m].");
  Vector3Property(c, "end_m", &TrajectoryOptions::end_m, "Line end [m].");
  c.def("validate", [](const TrajectoryOptions& o) {
    std::string why;
    if (!o.IsValid(&why)) throw std::invalid_argument(why);
  });
}

void DefineScenarioFields(py::class_<Scenario>& c) {
  c.def_readwrite("name", &Scenario::name)
      .def_readwrite("description", &Scenario::description)
      .def_readwrite("controller", &Scenario::controller, "The controller simulate runs.")
      .def_readwrite("controllers", &Scenario::controllers, "The controllers a gap compares.")
      .def_readwrite("duration_s", &Scenario::duration_s, "Run duration [s].")
      .def_readwrite("seed", &Scenario::seed, "Seed of every random draw.")
      .def_readwrite("verify_samples", &Scenario::verify_samples)
      .def_readonly("source_path", &Scenario::source_path, "The file it was read from, or ''.")
      .def_property(
          "sample_time_s", [](const Scenario& s) { return s.common.sample_time_s; },
          [](Scenario& s, double T) { s.common.sample_time_s = T; }, "T [s] (eq. 1).")
      .def_property(
          "Q", [](const Scenario& s) { return ToNumpy(s.common.Q); },
          [](Scenario& s, py::handle v) { s.common.Q = Matrix3Arg(v, "Q"); },
          "Task error weight (eq. 5), shape (3, 3).")
      .def_property(
          "R", [](const Scenario& s) { return ToNumpy(s.common.R); },
          [](Scenario& s, py::handle v) { s.common.R = Matrix6Arg(v, "R"); },
          "Control weight (eq. 5), shape (6, 6).")
      .def_property(
          "q0", [](const Scenario& s) { return ToNumpy(s.q0); },
          [](Scenario& s, py::handle v) { s.q0 = Vector6Arg(v, "q0"); }, "q(0) [rad], shape (6,).")
      .def_property(
          "speed_limit_mode",
          [](const Scenario& s) {
            return std::string(controller::ToString(s.common.speed_limit_mode));
          },
          [](Scenario& s, const std::string& v) {
            s.common.speed_limit_mode = controller::SpeedLimitModeFromString(v);
          },
          "clamp, scale or none.")
      .def_property(
          "feedforward",
          [](const Scenario& s) { return std::string(controller::ToString(s.feedforward)); },
          [](Scenario& s, const std::string& v) {
            s.feedforward = controller::FeedForwardRuleFromString(v);
          },
          "The feed-forward rule u_d: zero, jacobian_pinv, previous_jacobian, reference_joint.")
      .def_property(
          "model", [](const Scenario& s) { return Model(s.model); },
          [](Scenario& s, const Model& m) { s.model = m.model(); }, "The arm (a copy).")
      .def_property(
          "reference", [](Scenario& s) -> TrajectoryOptions& { return s.reference; },
          [](Scenario& s, const TrajectoryOptions& r) { s.reference = r; },
          py::return_value_policy::reference_internal,
          "The reference (a view: setting its fields changes the scenario).");
}

void DefineScenarioMethods(py::class_<Scenario>& c) {
  c.def(
       "option_sections",
       [](const Scenario& s) {
         std::vector<std::string> names;
         for (std::size_t i = 0; i < s.options.size(); ++i) names.emplace_back(s.options.name(i));
         return names;
       },
       "The controllers' option sections (YAML keys), in registry order.")
      .def("options", &GetOptions, py::arg("section"),
           "Every field of an option section (e.g. 'clik') as a dict.")
      .def("set_options", &SetOptions, py::arg("section"), py::arg("values"),
           "Sets the fields a dict holds; ValueError naming section.key on a bad value or an "
           "unknown key (then nothing is changed).")
      .def("validate", &Scenario::Validate, "Raises ValueError naming the first invalid field.")
      .def(
          "to_yaml", [](const Scenario& s) { return scenarios::ToYaml(s); },
          "The resolved scenario as YAML (parse_scenario reads it back).")
      .def("copy", [](const Scenario& s) { return Scenario(s); })
      .def("__copy__", [](const Scenario& s) { return Scenario(s); })
      .def("__deepcopy__", [](const Scenario& s, py::dict) { return Scenario(s); })
      .def("__repr__", [](const Scenario& s) {
        return "lyapac.Scenario('" + s.name + "', controller='" + s.controller + "')";
      });
}

}  // namespace

void RegisterScenario(py::module_& m) {
  RegisterReference(m);
  py::class_<Scenario> c(m, "Scenario", py::dynamic_attr(),
                         "A run spec (scenarios/scenario.h): plant, start, reference, seed, every "
                         "controller's options. Scenario() holds the defaults; load_scenario reads "
                         "a file.");
  c.def(py::init([] {
          Scenario s;
          s.model = ur::MakeUr10();  // a model with its limits (UrModel{} has no speed limits)
          return s;
        }),
        "The defaults of every field, on the nominal UR10.");
  DefineScenarioFields(c);
  DefineScenarioMethods(c);
  m.def(
      "load_scenario",
      [](const std::string& path, const std::vector<std::string>& overrides) {
        py::object s = py::cast(scenarios::LoadScenario(path, overrides));
        s.attr("overrides") = overrides;
        return s;
      },
      py::arg("path"), py::arg("overrides") = std::vector<std::string>{},
      "Reads and validates a scenario file with 'key.path=value' overrides (as the CLI's "
      "--set). Raises ValueError naming the field or every place the path was looked for.");
  m.def(
      "parse_scenario",
      [](const std::string& text, const std::vector<std::string>& overrides,
         const std::string& base_dir) {
        py::object s = py::cast(scenarios::ParseScenario(text, overrides, base_dir));
        s.attr("overrides") = overrides;
        return s;
      },
      py::arg("text"), py::arg("overrides") = std::vector<std::string>{}, py::arg("base_dir") = ".",
      "As load_scenario, from YAML text.");
  m.def("controller_names", &scenarios::ControllerNames,
        "Every registered controller name (controller/registry.h).");
}

}  // namespace lyapac::python
