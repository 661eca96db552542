#pragma once
// Shared pieces of the lyapac Python module: the registration function of each part, numpy
// argument checks that name the field, and the nlohmann::json <-> Python conversion.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <Eigen/Core>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "ur/kinematics.h"
#include "ur/model.h"
#include "ur/types.h"

namespace lyapac::python {

namespace py = pybind11;

/// A C-contiguous float64 array (numpy's "forcecast": a copy only when the input is not one).
using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

/// `obj` as a float64 array of `shape` (−1: any length). Throws std::invalid_argument (Python
/// ValueError) "field: expected shape (6,), got (3,)" for another shape or a non-numeric input,
/// and "field[i]: expected a finite value, got nan" for a NaN or an infinity when `finite`.
DoubleArray ArrayArg(py::handle obj, std::initializer_list<py::ssize_t> shape,
                     const std::string& field, bool finite = true);
/// ArrayArg of shape (6,), (3,), (3, 3), (6, 6), (3, 6), (4, 4), copied into the fixed type.
Vector6d Vector6Arg(py::handle obj, const std::string& field);
Vector3d Vector3Arg(py::handle obj, const std::string& field);
Matrix3d Matrix3Arg(py::handle obj, const std::string& field);
Matrix6d Matrix6Arg(py::handle obj, const std::string& field);
Matrix36d Matrix36Arg(py::handle obj, const std::string& field);
Matrix4d Matrix4Arg(py::handle obj, const std::string& field);

/// A new numpy array holding a copy of an Eigen vector (1-D) or matrix (2-D, row-major: numpy's
/// order).
template <typename D>
py::array_t<double> ToNumpy(const Eigen::MatrixBase<D>& m) {
  if constexpr (D::ColsAtCompileTime == 1) {
    py::array_t<double> a(static_cast<py::ssize_t>(m.size()));
    double* p = a.mutable_data();
    for (Eigen::Index i = 0; i < m.size(); ++i) p[i] = m(i);
    return a;
  } else {
    py::array_t<double> a({static_cast<py::ssize_t>(m.rows()), static_cast<py::ssize_t>(m.cols())});
    double* p = a.mutable_data();
    for (Eigen::Index r = 0; r < m.rows(); ++r) {
      for (Eigen::Index c = 0; c < m.cols(); ++c) *p++ = m(r, c);
    }
    return a;
  }
}
/// Rows of fixed-size vectors as an (n, dim) array.
template <typename V>
py::array_t<double> RowsToNumpy(const std::vector<V>& rows) {
  const auto n = static_cast<py::ssize_t>(rows.size());
  const auto dim = static_cast<py::ssize_t>(V::RowsAtCompileTime);
  py::array_t<double> a({n, dim});
  double* p = a.mutable_data();
  for (const V& r : rows) {
    for (py::ssize_t i = 0; i < dim; ++i) *p++ = r[i];
  }
  return a;
}
/// An (n, dim) array as a vector of fixed-size rows; throws as ArrayArg. n = −1: any.
template <typename V>
std::vector<V> RowsArg(py::handle obj, py::ssize_t n, const std::string& field) {
  const DoubleArray a = ArrayArg(obj, {n, V::RowsAtCompileTime}, field);
  std::vector<V> rows(static_cast<std::size_t>(a.shape(0)));
  const double* p = a.data();
  for (V& r : rows) {
    for (int i = 0; i < V::RowsAtCompileTime; ++i) r[i] = *p++;
  }
  return rows;
}

/// A JSON value as Python objects (null → None, numbers → int/float, arrays → list, objects →
/// dict), and back (dict keys must be str; numpy scalars and arrays are accepted).
py::object JsonToPython(const nlohmann::json& j);
nlohmann::json PythonToJson(py::handle obj, const std::string& field = "value");

/// The model wrapper: an immutable ur::UrModel and its kinematics workspace.
class Model {
 public:
  explicit Model(ur::UrModel model);
  const ur::UrModel& model() const { return model_; }
  ur::Ur10Data& data() { return data_; }

 private:
  ur::UrModel model_;
  ur::Ur10Data data_;  // FK scratch (the GIL serialises calls on one Model)
};

void RegisterErrors(py::module_& m);
void RegisterUr(py::module_& m);
void RegisterScenario(py::module_& m);
void RegisterController(py::module_& m);
void RegisterSolvers(py::module_& m);
void RegisterRuns(py::module_& m);
void RegisterUrSim(py::module_& m);

}  // namespace lyapac::python
