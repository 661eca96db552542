// lyapac.UrSim: the loopback UR controller simulator (ur_sim/ur_sim.h) for tests.
#include <pybind11/stl.h>

#include <memory>
#include <optional>
#include <string>

#include "python/src/bindings.h"
#include "ur/model.h"
#include "ur_sim/ur_sim.h"

namespace lyapac::python {

namespace {

using ur_sim::UrSim;

std::unique_ptr<UrSim> MakeSim(const std::string& model, std::optional<double> rate_hz,
                               py::handle q0, bool lockstep, double max_runtime_s) {
  UrSim::Options o;
  o.rtde_port = o.script_port = o.dashboard_port = o.primary_port = 0;  // free ports
  o.model = ur::ModelTypeFromString(model);
  o.rate_hz = rate_hz.value_or(ur::ControllerRateHz(o.model));
  if (!q0.is_none()) {
    const Vector6d q = Vector6Arg(q0, "q0");
    for (int i = 0; i < 6; ++i) o.q0[static_cast<std::size_t>(i)] = q[i];
  }
  o.lockstep = lockstep;
  o.max_runtime_s = max_runtime_s;
  return std::make_unique<UrSim>(o);
}

void Start(UrSim& s) {
  std::string why;
  if (!s.Start(&why)) throw std::runtime_error("ur-sim: " + why);
}

py::dict StateDict(const UrSim& s) {
  const ur_sim::SimState st = s.state();
  py::dict d;
  d["timestamp_s"] = st.timestamp_s;
  d["control_step"] = st.control_step;
  d["q"] = std::vector<double>(st.q.begin(), st.q.end());
  d["qd"] = std::vector<double>(st.qd.begin(), st.qd.end());
  d["speed_scaling"] = st.speed_scaling;
  return d;
}

py::dict StatsDict(const UrSim& s) {
  const ur_sim::SimStats st = s.stats();
  py::dict d;
  d["ticks"] = st.ticks;
  d["packages_sent"] = st.packages_sent;
  d["rtde_connections"] = st.rtde_connections;
  d["script_lines"] = st.script_lines;
  d["script_rejected"] = st.script_rejected;
  d["protective_stops"] = st.protective_stops;
  return d;
}

}  // namespace

void RegisterUrSim(py::module_& m) {
  py::class_<UrSim>(m, "UrSim",
                    "The loopback UR simulator (RTDE, script, dashboard and primary ports on "
                    "127.0.0.1, each a free port). A context manager: start on enter, stop on "
                    "exit.")
      .def(py::init(&MakeSim), py::arg("model") = "ur10", py::arg("rate_hz") = py::none(),
           py::arg("q0") = py::none(), py::arg("lockstep") = false, py::arg("max_runtime_s") = 0.0,
           "rate_hz defaults to the model's controller rate (125 Hz CB3, 500 Hz e-Series).")
      .def("start", &Start, "Binds the ports and starts the event loop; RuntimeError on failure.")
      .def("stop", &UrSim::Stop, py::call_guard<py::gil_scoped_release>(),
           "Ends the event loop (idempotent).")
      .def_property_readonly("running", &UrSim::running)
      .def_property_readonly("rtde_port", &UrSim::rtde_port)
      .def_property_readonly("script_port", &UrSim::script_port)
      .def_property_readonly("dashboard_port", &UrSim::dashboard_port)
      .def_property_readonly("primary_port", &UrSim::primary_port)
      .def("state", &StateDict, "The published arm state: timestamp_s, control_step, q, qd, ...")
      .def("stats", &StatsDict, "Counters: ticks, packages_sent, script_lines, ...")
      .def(
          "__enter__",
          [](UrSim& s) -> UrSim& {
            Start(s);
            return s;
          },
          py::return_value_policy::reference)
      .def("__exit__", [](UrSim& s, py::args) {
        py::gil_scoped_release release;
        s.Stop();
      });
}

}  // namespace lyapac::python
