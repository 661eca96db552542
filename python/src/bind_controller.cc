// Controllers and the Lyapunov filter as callables, the reference curve, and lyapac.simulate
// (controller/registry.h, controller/lyapunov_filter.h, reports/simulation_report.h).
#include <pybind11/stl.h>

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "controller/lyapunov_filter.h"
#include "controller/registry.h"
#include "controller/simulation.h"
#include "controller/trajectory.h"
#include "python/src/bindings.h"
#include "reports/simulation_report.h"
#include "scenarios/scenario.h"

namespace lyapac::python {

namespace {

using controller::StepOutput;

// A reference curve x_d(t).
struct Curve {
  std::shared_ptr<const controller::Trajectory> trajectory;
};

// A registered controller with its step output (one Step at a time: the GIL serialises calls).
struct Controller {
  std::unique_ptr<controller::KinematicController> impl;
  StepOutput out;
};

StepOutput Step(Controller& c, int k, py::handle q, py::handle x_d, py::handle x_d_next) {
  const Vector6d qv = Vector6Arg(q, "q");
  const Vector3d xd = Vector3Arg(x_d, "x_d");
  const Vector3d xn = Vector3Arg(x_d_next, "x_d_next");
  c.impl->Step(k, qv, xd, xn, &c.out);
  return c.out;
}

void RegisterStepOutput(py::module_& m) {
  py::class_<StepOutput> c(m, "StepOutput", "What one control step produced (controller.h).");
  c.def_property_readonly(
       "status", [](const StepOutput& o) { return std::string(controller::ToString(o.status)); })
      .def_readonly("psi", &StepOutput::psi, "psi(k) = 1/2 (e'Qe + u_e'R u_e) (eq. 5).")
      .def_readonly("clamped", &StepOutput::clamped)
      .def_readonly("limited_joints", &StepOutput::limited_joints)
      .def_readonly("critic_flags", &StepOutput::critic_flags)
      .def_readonly("filter_flags", &StepOutput::filter_flags)
      .def_readonly("actor_norm", &StepOutput::actor_norm)
      .def_readonly("critic_norm", &StepOutput::critic_norm);
#define LYAPAC_PY_VECTOR(field, doc) \
  c.def_property_readonly(           \
      #field, [](const StepOutput& o) { return ToNumpy(o.field); }, doc)
  LYAPAC_PY_VECTOR(u, "Command sent (after speed limiting) [rad/s], (6,).");
  LYAPAC_PY_VECTOR(u_raw, "Controller output before limiting [rad/s].");
  LYAPAC_PY_VECTOR(u_d, "Feed-forward u_d(k) [rad/s].");
  LYAPAC_PY_VECTOR(u_actor, "The actor's u before the Lyapunov filter (ac-certified).");
  LYAPAC_PY_VECTOR(x, "f(q(k)) [m], (3,).");
  LYAPAC_PY_VECTOR(e, "e(k) = x_d(k) - x(k) [m] (eq. 3).");
  LYAPAC_PY_VECTOR(G, "G(k) = x_d(k+1) - x_d(k) [m].");
  LYAPAC_PY_VECTOR(e_next, "Predicted e(k+1) = e + G - T J u [m].");
  LYAPAC_PY_VECTOR(J, "Position Jacobian at q(k), (3, 6).");
  LYAPAC_PY_VECTOR(lambda_hat, "Critic output at k.");
  LYAPAC_PY_VECTOR(u_star, "Actor target (eq. 12).");
#undef LYAPAC_PY_VECTOR
}

py::dict FilterResultDict(const controller::LyapunovFilterResult& r) {
  py::dict d;
  d["u"] = ToNumpy(r.u);
  d["u_plant"] = ToNumpy(r.u_plant);
  d["flags"] = r.flags;
  d["g"] = r.g;
  d["beta"] = r.beta;
  d["y"] = r.y;
  d["mu"] = r.mu;
  d["qp_solves"] = r.qp_solves;
  return d;
}

py::dict FilterConstantsDict(const controller::LyapunovFilterConstants& k) {
  py::dict d;
  d["sample_time_s"] = k.sample_time_s;
  d["Q"] = ToNumpy(k.Q);
  d["lambda_min_Q"] = k.lambda_min_Q;
  d["lambda_max_Q"] = k.lambda_max_Q;
  d["H_m"] = k.H_m;
  d["c"] = k.c;
  d["alpha"] = k.alpha;
  d["ball_radius_m"] = k.ball_radius_m;
  d["b_floor"] = k.b_floor;
  d["margin_rel"] = k.margin_rel;
  d["margin_abs"] = k.margin_abs;
  d["qd_max_rad_s"] = ToNumpy(k.qd_max_rad_s);
  d["actuator"] = k.actuator;
  d["margin_actuator"] = k.margin_actuator;
  return d;
}

std::unique_ptr<controller::LyapunovFilter> MakeFilter(const Model& model, double T, py::handle Q,
                                                       py::handle R, double alpha, double ball_m,
                                                       double H_m, bool include_remainder) {
  controller::LyapunovFilterOptions o;
  o.alpha = alpha;
  o.ball_radius_m = ball_m;
  o.remainder_bound_m = H_m;
  o.include_remainder = include_remainder;
  return std::make_unique<controller::LyapunovFilter>(model.model(), T, Matrix3Arg(Q, "Q"),
                                                      Matrix6Arg(R, "R"), o);
}

py::dict Filter(const controller::LyapunovFilter& f, py::handle u_hat, py::handle e, py::handle G,
                py::handle J, py::handle u_prev) {
  controller::LyapunovFilterResult r;
  const Vector6d up = u_prev.is_none() ? Vector6d::Zero() : Vector6Arg(u_prev, "u_prev");
  f.Filter(Vector6Arg(u_hat, "u_hat"), Vector3Arg(e, "e"), Vector3Arg(G, "G"), Matrix36Arg(J, "J"),
           &r, u_prev.is_none() ? nullptr : &up);
  return FilterResultDict(r);
}

void RegisterFilter(py::module_& m) {
  py::class_<controller::LyapunovFilter> c(
      m, "LyapunovFilter",
      "The one-step Lyapunov filter of ac-certified (controller/lyapunov_filter.h): the command "
      "nearest u_hat in the R norm that makes the true V(e) = 1/2 e'Qe decrease by (1 - alpha).");
  c.def(py::init(&MakeFilter), py::arg("model"), py::arg("sample_time_s"), py::arg("Q"),
        py::arg("R"), py::arg("alpha") = controller::LyapunovFilterOptions{}.alpha,
        py::arg("ball_radius_m") = controller::LyapunovFilterOptions{}.ball_radius_m,
        py::arg("remainder_bound_m") = 0.0, py::arg("include_remainder") = true,
        "Raises ValueError naming the field for invalid options, T <= 0, Q or R not SPD.")
      .def("__call__", &Filter, py::arg("u_hat"), py::arg("e"), py::arg("G"), py::arg("J"),
           py::arg("u_prev") = py::none(),
           "Filters u_hat (6,) at error e (3,), reference step G (3,) and position Jacobian J "
           "(3, 6): dict u, u_plant, flags, g, beta, y, mu, qp_solves.")
      .def(
          "constraint",
          [](const controller::LyapunovFilter& f, py::handle u, py::handle e, py::handle G,
             py::handle J) {
            return f.Constraint(Vector6Arg(u, "u"), Vector3Arg(e, "e"), Vector3Arg(G, "G"),
                                Matrix36Arg(J, "J"));
          },
          py::arg("u"), py::arg("e"), py::arg("G"), py::arg("J"),
          "g(u): what the filter keeps <= 0.")
      .def_property_readonly(
          "constants",
          [](const controller::LyapunovFilter& f) { return FilterConstantsDict(f.constants()); },
          "The constants the filter works with (T, Q, H, c, alpha, ball, margins, limits).");
}

void RegisterControllerClass(py::module_& m) {
  py::class_<Controller> c(m, "Controller",
                           "A registered controller (controller/registry.h) built for a run.");
  c.def("__call__", &Step, py::arg("k"), py::arg("q"), py::arg("x_d"), py::arg("x_d_next"),
        "One control step at sample k with q(k) (6,), x_d(k) and x_d(k+1) (3,): a StepOutput "
        "(its u is the command). Learning controllers update their weights.")
      .def_property_readonly("name",
                             [](const Controller& c) { return std::string(c.impl->name()); })
      .def_property_readonly("learns", [](const Controller& c) { return c.impl->learns(); })
      .def(
          "reset", [](Controller& c) { c.impl->Reset(); }, "Back to the initial weights.")
      .def_property_readonly(
          "lyapunov_filter", [](const Controller& c) { return c.impl->lyapunov_filter(); },
          py::return_value_policy::reference_internal,
          "The controller's LyapunovFilter (ac-certified), or None.");
  m.def(
      "make_controller",
      [](const scenarios::Scenario& s, std::optional<std::string> name) {
        return Controller{controller::MakeController(s, name.value_or(s.controller)), {}};
      },
      py::arg("scenario"), py::arg("name") = py::none(),
      "Builds the controller `name` (default: the scenario's) for the scenario's run. Raises "
      "ValueError 'controller: expected one of ...' for an unknown name.");
  py::class_<Curve>(m, "Curve", "A reference curve x_d(t) [m].")
      .def(
          "__call__", [](const Curve& c, double t) { return ToNumpy(c.trajectory->Position(t)); },
          py::arg("t"), "x_d(t) [m], (3,).")
      .def(
          "positions",
          [](const Curve& c, py::handle t) {
            const DoubleArray ts = ArrayArg(t, {-1}, "t");
            std::vector<Vector3d> x(static_cast<std::size_t>(ts.shape(0)));
            for (std::size_t i = 0; i < x.size(); ++i) x[i] = c.trajectory->Position(ts.data()[i]);
            return RowsToNumpy(x);
          },
          py::arg("t"), "x_d at every time of t (n,): (n, 3).");
  m.def(
      "make_reference",
      [](const scenarios::Scenario& s) { return Curve{controller::MakeTrajectory(s.reference)}; },
      py::arg("scenario"), "The scenario's reference curve.");
}

// One column of the steps: value(record) for every record.
template <typename T, typename F>
py::array_t<T> Column(const std::vector<controller::StepRecord>& steps, F value) {
  py::array_t<T> a(static_cast<py::ssize_t>(steps.size()));
  T* p = a.mutable_data();
  for (const controller::StepRecord& r : steps) *p++ = value(r);
  return a;
}

template <typename V, typename F>
py::array_t<double> VectorColumn(const std::vector<controller::StepRecord>& steps, F value) {
  std::vector<V> rows;
  rows.reserve(steps.size());
  for (const controller::StepRecord& r : steps) rows.push_back(value(r));
  return RowsToNumpy(rows);
}

py::dict StepsDict(const std::vector<controller::StepRecord>& s) {
  using R = controller::StepRecord;
  py::dict d;
  d["t"] = Column<double>(s, [](const R& r) { return r.t; });
  d["q"] = VectorColumn<Vector6d>(s, [](const R& r) { return r.q; });
  d["u"] = VectorColumn<Vector6d>(s, [](const R& r) { return r.u; });
  d["u_d"] = VectorColumn<Vector6d>(s, [](const R& r) { return r.u_d; });
  d["x"] = VectorColumn<Vector3d>(s, [](const R& r) { return r.x; });
  d["x_d"] = VectorColumn<Vector3d>(s, [](const R& r) { return r.x_d; });
  d["e"] = VectorColumn<Vector3d>(s, [](const R& r) { return r.e; });
  d["e_norm"] = Column<double>(s, [](const R& r) { return r.e_norm; });
  d["running_rms"] = Column<double>(s, [](const R& r) { return r.running_rms; });
  d["actor_norm"] = Column<double>(s, [](const R& r) { return r.actor_norm; });
  d["critic_norm"] = Column<double>(s, [](const R& r) { return r.critic_norm; });
  d["psi"] = Column<double>(s, [](const R& r) { return r.psi; });
  d["clamped"] = Column<bool>(s, [](const R& r) { return r.clamped; });
  d["limited_joints"] = Column<int>(s, [](const R& r) { return r.limited_joints; });
  d["critic_flags"] = Column<std::uint32_t>(s, [](const R& r) { return r.critic_flags; });
  d["filter_flags"] = Column<std::uint32_t>(s, [](const R& r) { return r.filter_flags; });
  d["status"] = Column<int>(s, [](const R& r) { return static_cast<int>(r.status); });
  d["G_minus_Gd_norm"] = Column<double>(s, [](const R& r) { return r.G_minus_Gd_norm; });
  d["delta_ec_norm"] = Column<double>(s, [](const R& r) { return r.delta_ec_norm; });
  d["q_pred"] = VectorColumn<Vector6d>(s, [](const R& r) { return r.q_pred; });
  d["e_pred_norm"] = Column<double>(s, [](const R& r) { return r.e_pred_norm; });
  return d;
}

// The scenario with the call's typed overrides, validated before anything runs.
scenarios::Scenario RunOf(const scenarios::Scenario& scenario, std::optional<std::string> ctl,
                          std::optional<double> duration_s, std::optional<std::uint64_t> seed) {
  scenarios::Scenario s = scenario;
  if (ctl) s.controller = *ctl;
  if (duration_s) {
    if (!(*duration_s > 0.0)) {
      throw std::invalid_argument("duration_s: expected a value > 0, got " +
                                  std::to_string(*duration_s));
    }
    s.duration_s = *duration_s;
  }
  if (seed) s.seed = *seed;
  s.Validate();
  if (controller::FindController(s.controller) == nullptr) {
    throw std::invalid_argument("controller: expected one of " +
                                controller::ControllerNameList(", ") + ", got '" + s.controller +
                                "'");
  }
  return s;
}

py::dict Simulate(const scenarios::Scenario& scenario, std::optional<std::string> ctl,
                  std::optional<double> duration_s, std::optional<std::uint64_t> seed,
                  std::optional<std::string> out) {
  const scenarios::Scenario s = RunOf(scenario, std::move(ctl), duration_s, seed);
  controller::SimulationResult result;
  {
    py::gil_scoped_release release;
    result = reports::SimulateScenario(s);
    if (out) reports::WriteSimulationRun(*out, s, result);
  }
  py::dict d = StepsDict(result.steps);
  d["summary"] = JsonToPython(reports::SummaryJson(s, s.controller, result.summary));
  return d;
}

}  // namespace

void RegisterController(py::module_& m) {
  RegisterStepOutput(m);
  RegisterFilter(m);
  RegisterControllerClass(m);
  m.def("simulate", &Simulate, py::arg("scenario"), py::arg("controller") = py::none(),
        py::arg("duration_s") = py::none(), py::arg("seed") = py::none(),
        py::arg("out") = py::none(),
        "The closed-loop run of `lyapac simulate` (the same library calls): a dict of numpy "
        "arrays, one row per step (t, q, u, u_d, x, x_d, e, e_norm, running_rms, psi, clamped, "
        "status, ...) and 'summary', what summary.json holds. With out, the run directory is "
        "written too. The GIL is released while it runs.");
  m.def(
      "step_status_names",
      [] {
        std::vector<std::string> n;
        for (const auto& e : controller::kStepStatusNames) n.emplace_back(e.name);
        return n;
      },
      "Names of the 'status' codes of simulate's steps, by value.");
  m.def(
      "filter_flag_names",
      [] {
        return std::map<std::string, std::uint32_t>{{"active", controller::kFilterActive},
                                                    {"box_active", controller::kFilterBoxActive},
                                                    {"constraint", controller::kFilterConstraint},
                                                    {"infeasible", controller::kFilterInfeasible},
                                                    {"in_ball", controller::kFilterInBall}};
      },
      "The bits of a Lyapunov filter's 'flags' (controller/lyapunov_filter.h FilterFlag) by "
      "name: active, box_active, constraint, infeasible, in_ball.");
}

}  // namespace lyapac::python
