// The lyapac Python module: Python bindings of the lyapac library (issue 30).
#include <stdexcept>

#include "cli/commands.h"
#include "lyapac_build_info.h"
#include "python/src/bindings.h"
#include "reports/provenance.h"

namespace lyapac::python {

void RegisterErrors(py::module_& m) {
  // std::invalid_argument (bad input, the field named) is ValueError by pybind11's own
  // translation; the CLI parsers' UsageError (expect=, junit=) is bad input too.
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const cli::UsageError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    }
  });
  m.attr("__git_revision__") = reports::GitRevision();
}

}  // namespace lyapac::python

PYBIND11_MODULE(lyapac, m) {
  namespace lp = lyapac::python;
  m.doc() =
      "lyapac: verification toolkit for Lyapunov-based actor-critic kinematic control of UR arms "
      "(the C++ library's Python bindings; numpy arrays in and out, ValueError naming the field "
      "for bad input).";
  m.attr("__version__") = LYAPAC_VERSION;
  lp::RegisterErrors(m);
  lp::RegisterUr(m);
  lp::RegisterScenario(m);
  lp::RegisterController(m);
  lp::RegisterSolvers(m);
  lp::RegisterRuns(m);
  lp::RegisterUrSim(m);
}
