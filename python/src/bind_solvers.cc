// The finite-horizon tracking problem and its Riccati and Ipopt solvers (solvers/).
#include <pybind11/stl.h>

#include <memory>
#include <optional>
#include <string>

#include "controller/trajectory.h"
#include "python/src/bindings.h"
#include "scenarios/scenario.h"
#include "solvers/ground_truth.h"
#include "solvers/ipopt_solver.h"
#include "solvers/riccati_solver.h"
#include "solvers/task_map.h"
#include "solvers/tracking_problem.h"

namespace lyapac::python {

namespace {

using solvers::TrackingProblem;
using solvers::TrackingProblemSpec;

struct Problem {
  std::shared_ptr<const TrackingProblem> impl;
};

// Sets optional limits of the spec from a model and the call's arrays.
void ApplyLimits(const ur::UrModel& model, py::handle q_min, py::handle q_max, py::handle qd_max,
                 TrackingProblemSpec* spec) {
  spec->q_min_rad = q_min.is_none() ? model.q_min_rad : Vector6Arg(q_min, "q_min");
  spec->q_max_rad = q_max.is_none() ? model.q_max_rad : Vector6Arg(q_max, "q_max");
  spec->qd_max_rad_s = qd_max.is_none() ? model.qd_max_rad_s : Vector6Arg(qd_max, "qd_max");
}

Problem MakeProblem(const Model& model, double T, py::handle Q, py::handle R, py::handle q0,
                    py::handle x_d, py::handle u_d, py::handle Q_terminal, bool position_limits,
                    bool speed_limits, py::handle q_min, py::handle q_max, py::handle qd_max) {
  TrackingProblemSpec spec;
  spec.sample_time_s = T;
  spec.Q = Matrix3Arg(Q, "Q");
  spec.R = Matrix6Arg(R, "R");
  spec.q0 = Vector6Arg(q0, "q0");
  spec.x_d = RowsArg<Vector3d>(x_d, -1, "x_d");
  const py::ssize_t N = static_cast<py::ssize_t>(spec.x_d.size()) - 1;
  spec.u_d = u_d.is_none()
                 ? std::vector<Vector6d>(static_cast<std::size_t>(std::max<py::ssize_t>(N, 0)),
                                         Vector6d::Zero())
                 : RowsArg<Vector6d>(u_d, N, "u_d");
  if (!Q_terminal.is_none()) spec.Q_terminal = Matrix3Arg(Q_terminal, "Q_terminal");
  spec.enforce_position_limits = position_limits;
  spec.enforce_speed_limits = speed_limits;
  ApplyLimits(model.model(), q_min, q_max, qd_max, &spec);
  auto map = std::make_shared<solvers::Ur10TaskMap>(model.model());
  return Problem{std::make_shared<TrackingProblem>(map, std::move(spec))};
}

// The gap's problem for a scenario (solvers/ground_truth.h): horizon N steps, the run's
// reference, feed-forward along the reference path, the model's limits enforced.
Problem ScenarioProblem(const scenarios::Scenario& s, int horizon_steps) {
  const solvers::GroundTruthSetup setup = solvers::MakeGroundTruthSetup(s, horizon_steps);
  const auto ref = controller::MakeTrajectory(s.reference);
  auto map = std::make_shared<solvers::Ur10TaskMap>(setup.model);
  return Problem{std::make_shared<TrackingProblem>(map, solvers::MakeGroundTruthSpec(setup, *ref))};
}

solvers::Trajectory TrajectoryArg(const Problem& p, py::handle q, py::handle u) {
  solvers::Trajectory t;
  t.u = RowsArg<Vector6d>(u, p.impl->horizon(), "u");
  t.q = q.is_none() ? p.impl->Rollout(t.u).q : RowsArg<Vector6d>(q, p.impl->horizon() + 1, "q");
  return t;
}

py::dict SummaryDict(const solvers::Summary& s) {
  py::dict d;
  d["backend"] = std::string(solvers::ToString(s.backend));
  d["status"] = std::string(solvers::ToString(s.status));
  d["converged"] = s.converged();
  d["message"] = s.message;
  d["cost"] = s.cost;
  d["iterations"] = s.iterations;
  d["solve_time_s"] = s.solve_time_s;
  d["constraint_violation"] = s.constraint_violation;
  d["kkt_residual"] = s.kkt_residual;
  d["reduced_gradient"] = s.reduced_gradient;
  d["q"] = RowsToNumpy(s.solution.q);
  d["u"] = RowsToNumpy(s.solution.u);
  d["costate"] = RowsToNumpy(s.costate);
  d["brief_report"] = s.BriefReport();
  return d;
}

template <typename T>
void Take(py::dict& options, const char* key, T* value) {
  if (!options.contains(key)) return;
  try {
    *value = options[key].cast<T>();
  } catch (const py::cast_error&) {
    throw std::invalid_argument(std::string("options.") + key + ": expected a " + py::type_id<T>() +
                                ", got " + std::string(py::repr(options[key])));
  }
  PyDict_DelItemString(options.ptr(), key);
}

void CheckEmpty(const py::dict& rest, const std::string& backend) {
  for (auto [k, v] : rest) {
    throw std::invalid_argument("options." + std::string(py::str(k)) + ": unknown " + backend +
                                " option");
  }
}

solvers::Summary SolveRiccati(const Problem& p, py::dict o, const solvers::Trajectory* guess) {
  solvers::RiccatiSolver::Options opt;
  Take(o, "tol", &opt.tol);
  Take(o, "complementarity_tol", &opt.complementarity_tol);
  Take(o, "max_iterations", &opt.max_iterations);
  Take(o, "max_time_s", &opt.max_time_s);
  Take(o, "unconstrained_first", &opt.unconstrained_first);
  Take(o, "capture_log", &opt.capture_log);
  CheckEmpty(o, "riccati");
  const solvers::RiccatiSolver solver(opt);
  py::gil_scoped_release release;
  return solver.Solve(*p.impl, guess);
}

solvers::Summary SolveIpopt(const Problem& p, py::dict o, const solvers::Trajectory* guess) {
  solvers::IpoptSolver::Options opt;
  Take(o, "tol", &opt.tol);
  Take(o, "acceptable_tol", &opt.acceptable_tol);
  Take(o, "max_iter", &opt.max_iter);
  Take(o, "max_cpu_time_s", &opt.max_cpu_time_s);
  Take(o, "hessian_approximation", &opt.hessian_approximation);
  Take(o, "linear_solver", &opt.linear_solver);
  Take(o, "mu_strategy", &opt.mu_strategy);
  Take(o, "print_level", &opt.print_level);
  Take(o, "capture_log", &opt.capture_log);
  CheckEmpty(o, "ipopt");
  const solvers::IpoptSolver solver(opt);
  py::gil_scoped_release release;
  return solver.Solve(*p.impl, guess);
}

py::dict Solve(const Problem& p, const std::string& backend, py::handle initial_u,
               const py::dict& options) {
  std::optional<solvers::Trajectory> guess;
  if (!initial_u.is_none()) guess = TrajectoryArg(p, py::none(), initial_u);
  const solvers::Trajectory* g = guess ? &*guess : nullptr;
  py::dict o = options.attr("copy")();  // Take removes the keys it reads
  switch (solvers::BackendFromString(backend)) {
    case solvers::Backend::kRiccati:
      return SummaryDict(SolveRiccati(p, o, g));
    case solvers::Backend::kIpopt:
      return SummaryDict(SolveIpopt(p, o, g));
    default:
      break;
  }
  throw std::invalid_argument("backend: expected riccati or ipopt, got '" + backend + "'");
}

void DefineProblemMethods(py::class_<Problem>& c) {
  c.def_property_readonly(
       "horizon", [](const Problem& p) { return p.impl->horizon(); }, "N, the number of controls.")
      .def_property_readonly("sample_time_s",
                             [](const Problem& p) { return p.impl->sample_time_s(); })
      .def_property_readonly(
          "x_d", [](const Problem& p) { return RowsToNumpy(p.impl->spec().x_d); },
          "Reference x_d(0..N) [m], (N+1, 3).")
      .def_property_readonly(
          "u_d", [](const Problem& p) { return RowsToNumpy(p.impl->spec().u_d); },
          "Feed-forward u_d(0..N-1) [rad/s], (N, 6).")
      .def_property_readonly("q0", [](const Problem& p) { return ToNumpy(p.impl->spec().q0); })
      .def(
          "rollout",
          [](const Problem& p, py::handle u) {
            return RowsToNumpy(p.impl->Rollout(RowsArg<Vector6d>(u, p.impl->horizon(), "u")).q);
          },
          py::arg("u"), "q(0..N) of q(k+1) = q(k) + T u(k) (eq. 1): (N+1, 6).")
      .def(
          "cost",
          [](const Problem& p, py::handle u, py::handle q) {
            return p.impl->Cost(TrajectoryArg(p, q, u));
          },
          py::arg("u"), py::arg("q") = py::none(),
          "sum psi(k) + terminal term at (q, u); q defaults to the rollout of u.")
      .def(
          "stage_costs",
          [](const Problem& p, py::handle u) {
            const std::vector<double> c = p.impl->StageCosts(TrajectoryArg(p, py::none(), u));
            return ToNumpy(
                Eigen::Map<const Eigen::VectorXd>(c.data(), static_cast<Eigen::Index>(c.size())));
          },
          py::arg("u"), "c(0..N) along the rollout of u.")
      .def(
          "reduced_gradient",
          [](const Problem& p, py::handle u) {
            std::vector<Vector6d> grad;
            const double V = p.impl->ReducedCostAndGradient(
                RowsArg<Vector6d>(u, p.impl->horizon(), "u"), &grad, nullptr);
            return py::make_tuple(V, RowsToNumpy(grad));
          },
          py::arg("u"), "(V(u), dV/du (N, 6)) by the co-state recursion (eq. 7).");
}

}  // namespace

void RegisterSolvers(py::module_& m) {
  py::class_<Problem> c(m, "TrackingProblem",
                        "The finite-horizon optimal tracking problem (solvers/tracking_problem.h) "
                        "on the arm's FK.");
  c.def(py::init(&MakeProblem), py::arg("model"), py::arg("sample_time_s"), py::arg("Q"),
        py::arg("R"), py::arg("q0"), py::arg("x_d"), py::arg("u_d") = py::none(),
        py::arg("Q_terminal") = py::none(), py::arg("enforce_position_limits") = false,
        py::arg("enforce_speed_limits") = false, py::arg("q_min") = py::none(),
        py::arg("q_max") = py::none(), py::arg("qd_max") = py::none(),
        "From arrays: x_d (N+1, 3) [m], u_d (N, 6) [rad/s] (default zero), limits default to "
        "the model's. Raises ValueError naming the field.");
  DefineProblemMethods(c);
  m.def("tracking_problem", &ScenarioProblem, py::arg("scenario"), py::arg("horizon_steps"),
        "The problem lyapac gap solves for a scenario over N steps (solvers/ground_truth.h).");
  m.def("solve", &Solve, py::arg("problem"), py::arg("backend") = "riccati",
        py::arg("initial_u") = py::none(), py::arg("options") = py::dict(),
        "Solves a TrackingProblem with the Riccati interior point or Ipopt from initial_u "
        "(N, 6) (default zero): a dict of the Summary (status, cost, iterations, residuals) with "
        "the solution q (N+1, 6), u (N, 6) and the co-states 'costate' (N, 6): row k is λ(k+1) "
        "(eq. 7), ∂V/∂u(k) = −R u_e(k) + T λ(k+1) (solvers/tracking_problem.h). options: the "
        "backend's Options "
        "fields (riccati: tol, complementarity_tol, max_iterations, max_time_s, "
        "unconstrained_first; ipopt: tol, acceptable_tol, max_iter, max_cpu_time_s, "
        "hessian_approximation, linear_solver, mu_strategy, print_level). The GIL is released.");
}

}  // namespace lyapac::python
