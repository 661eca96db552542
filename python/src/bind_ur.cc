// lyapac.model(...): forward kinematics, Jacobians and the closed-form IK branches (ur/).
#include <pybind11/stl.h>

#include <string>

#include "python/src/bindings.h"
#include "ur/ik.h"
#include "ur/kinematics.h"
#include "ur/model.h"

namespace lyapac::python {

namespace {

// q of a call: a (6,) float64 view of the input (no copy for a contiguous float64 array).
Eigen::Map<const Vector6d> JointsOf(const DoubleArray& a) {
  return Eigen::Map<const Vector6d>(a.data());
}

py::array_t<double> Fk(Model& m, py::handle q) {
  const DoubleArray qa = ArrayArg(q, {6}, "q");
  ur::ComputeForwardKinematics(m.model(), JointsOf(qa), &m.data());
  py::array_t<double> out({4, 4});
  Eigen::Map<Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(out.mutable_data()) =
      ur::TcpTransform(m.data());
  return out;
}

py::array_t<double> Position(Model& m, py::handle q) {
  const DoubleArray qa = ArrayArg(q, {6}, "q");
  ur::ComputeForwardKinematics(m.model(), JointsOf(qa), &m.data());
  return ToNumpy(m.data().p_BE);
}

py::array_t<double> Jacobian(Model& m, py::handle q, bool geometric) {
  const DoubleArray qa = ArrayArg(q, {6}, "q");
  ur::ComputeKinematics(m.model(), JointsOf(qa), &m.data());
  if (geometric) return ToNumpy(m.data().J_geometric);
  return ToNumpy(m.data().J_position);
}

py::dict IkBranchDict(const ur::IkSolutions& sol, int b) {
  py::dict d;
  d["branch"] = std::string(ur::ToString(ur::BranchFromIndex(b)));
  d["index"] = b;
  d["valid"] = sol.valid[b];
  d["note"] = std::string(ur::ToString(sol.why[b]));
  d["q"] = sol.valid[b] ? py::object(ToNumpy(sol.q[b])) : py::object(py::none());
  d["refine_iterations"] = sol.refine_iterations[b];
  return d;
}

py::list Ik(const Model& m, py::handle T, py::handle seed) {
  const Matrix4d pose = Matrix4Arg(T, "T");
  ur::IkSolutions sol = ur::SolveIk(m.model(), pose);
  if (!seed.is_none()) ur::ShiftToSeed(m.model(), Vector6Arg(seed, "seed"), &sol);
  py::list out;
  for (int b = 0; b < ur::kNumIkBranches; ++b) out.append(IkBranchDict(sol, b));
  return out;
}

py::object IkNearest(const Model& m, py::handle T, py::handle seed) {
  const ur::IkNearest n =
      ur::NearestBranch(m.model(), Matrix4Arg(T, "T"), Vector6Arg(seed, "seed"));
  if (!n.valid) return py::none();
  py::dict d;
  d["branch"] = std::string(ur::ToString(n.branch));
  d["index"] = n.index;
  d["q"] = ToNumpy(n.q);
  d["note"] = std::string(ur::ToString(n.why));
  d["distance_rad"] = n.distance_rad;
  return d;
}

py::list DhTable(const Model& m) {
  py::list l;
  for (const ur::DhJoint& j : m.model().dh) {
    py::dict d;
    d["a_m"] = j.a_m;
    d["d_m"] = j.d_m;
    d["alpha_rad"] = j.alpha_rad;
    d["theta_offset_rad"] = j.theta_offset_rad;
    l.append(d);
  }
  return l;
}

void DefineModelLimits(py::class_<Model>& c) {
  c.def_property_readonly(
       "name", [](const Model& m) { return std::string(ur::ToString(m.model().type)); },
       "The arm's name (\"ur10\", \"ur5e\", ...).")
      .def_property_readonly(
          "frame", [](const Model& m) { return std::string(ur::ToString(m.model().frame)); },
          "The reporting base frame: \"base\" (UR controller) or \"base_link\" (ROS).")
      .def_property_readonly(
          "q_min", [](const Model& m) { return ToNumpy(m.model().q_min_rad); },
          "Lower joint position limits [rad], shape (6,).")
      .def_property_readonly(
          "q_max", [](const Model& m) { return ToNumpy(m.model().q_max_rad); },
          "Upper joint position limits [rad], shape (6,).")
      .def_property_readonly(
          "qd_max", [](const Model& m) { return ToNumpy(m.model().qd_max_rad_s); },
          "Symmetric joint speed limits [rad/s], shape (6,).")
      .def_property_readonly("dh", &DhTable, "The nominal DH table: six dicts a_m, d_m, ...")
      .def(
          "fk_second_derivative_bound",
          [](const Model& m) { return ur::FkSecondDerivativeBound(m.model()); },
          "H [m]: an upper bound of ||D^2 f(q)[v, v]|| / ||v||^2 over all q.")
      .def("__repr__", [](const Model& m) {
        return "lyapac.Model('" + std::string(ur::ToString(m.model().type)) + "', frame='" +
               std::string(ur::ToString(m.model().frame)) + "')";
      });
}

void DefineModelKinematics(py::class_<Model>& c) {
  c.def("fk", &Fk, py::arg("q"),
        "Forward kinematics: the 4x4 TCP pose in the model's base frame for joint angles q "
        "[rad], shape (6,). Raises ValueError naming q for a wrong shape or a non-finite entry.")
      .def("position", &Position, py::arg("q"), "TCP position p_BE [m], shape (3,), at q.")
      .def(
          "jacobian", [](Model& m, py::handle q) { return Jacobian(m, q, false); }, py::arg("q"),
          "Position Jacobian dp_BE/dq [m/rad], shape (3, 6), at q.")
      .def(
          "geometric_jacobian", [](Model& m, py::handle q) { return Jacobian(m, q, true); },
          py::arg("q"),
          "Geometric Jacobian, shape (6, 6): rows 0-2 linear, 3-5 angular velocity, in the base "
          "frame.")
      .def("ik", &Ik, py::arg("T"), py::arg("seed") = py::none(),
           "The eight closed-form IK branches (ur/ik.h) of a 4x4 TCP pose T: a list of dicts "
           "branch, index, valid, note, q (None when invalid), refine_iterations. With seed, "
           "each branch is moved to the 2pi-equivalent nearest it within the joint limits.")
      .def("ik_nearest", &IkNearest, py::arg("T"), py::arg("seed"),
           "The IK branch nearest the seed (dict branch, index, q, note, distance_rad), or "
           "None when no branch is valid.")
      .def(
          "branch_of",
          [](const Model& m, py::handle q) {
            return std::string(ur::ToString(ur::BranchOf(m.model(), Vector6Arg(q, "q"))));
          },
          py::arg("q"), "The IK branch q belongs to (\"shoulder+ wrist+ elbow+\", ...).");
}

}  // namespace

void RegisterUr(py::module_& m) {
  py::class_<Model> c(m, "Model",
                      "A UR arm (ur/model.h) with its kinematics workspace. Immutable model; "
                      "results are fresh numpy arrays.");
  DefineModelLimits(c);
  DefineModelKinematics(c);
  static const std::string model_doc =
      "The nominal model of a UR arm by name (" + ur::ModelNamesList() +
      "), positions in frame \"base\" or \"base_link\". Raises ValueError for an unknown name.";
  m.def(
      "model",
      [](const std::string& name, const std::string& frame) {
        return Model(ur::ModelByName(name, ur::BaseFrameFromString(frame)));
      },
      py::arg("name") = "ur10", py::arg("frame") = "base", model_doc.c_str());
  m.def(
      "model_names",
      [] {
        std::vector<std::string> names;
        for (ur::ModelType t : ur::AllModelTypes()) names.emplace_back(ur::ToString(t));
        return names;
      },
      "Every model name lyapac.model accepts.");
}

}  // namespace lyapac::python
