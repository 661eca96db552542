// numpy argument checks and the nlohmann::json <-> Python conversion of the lyapac module.
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "python/src/bindings.h"

namespace lyapac::python {

namespace {
std::string ShapeText(const py::ssize_t* dims, py::ssize_t ndim) {
  std::ostringstream s;
  s << "(";
  for (py::ssize_t i = 0; i < ndim; ++i) s << (i ? ", " : "") << dims[i];
  s << (ndim == 1 ? ",)" : ")");
  return s.str();
}

std::string ExpectedShapeText(std::initializer_list<py::ssize_t> shape) {
  std::vector<py::ssize_t> dims(shape);
  std::ostringstream s;
  s << "(";
  for (std::size_t i = 0; i < dims.size(); ++i) {
    s << (i ? ", " : "");
    if (dims[i] < 0) {
      s << "n";
    } else {
      s << dims[i];
    }
  }
  s << (dims.size() == 1 ? ",)" : ")");
  return s.str();
}

template <typename M>
M FixedArg(py::handle obj, const std::string& field) {
  const DoubleArray a = M::ColsAtCompileTime == 1
                            ? ArrayArg(obj, {M::RowsAtCompileTime}, field)
                            : ArrayArg(obj, {M::RowsAtCompileTime, M::ColsAtCompileTime}, field);
  M out;
  const double* p = a.data();
  for (int r = 0; r < M::RowsAtCompileTime; ++r) {
    for (int c = 0; c < M::ColsAtCompileTime; ++c) out(r, c) = p[r * M::ColsAtCompileTime + c];
  }
  return out;
}
}  // namespace

DoubleArray ArrayArg(py::handle obj, std::initializer_list<py::ssize_t> shape,
                     const std::string& field, bool finite) {
  DoubleArray a = DoubleArray::ensure(obj);
  if (!a) {
    PyErr_Clear();
    throw std::invalid_argument(field + ": expected an array of numbers of shape " +
                                ExpectedShapeText(shape) + ", got " +
                                std::string(py::str(py::type::of(obj).attr("__name__"))));
  }
  bool ok = a.ndim() == static_cast<py::ssize_t>(shape.size());
  py::ssize_t i = 0;
  for (py::ssize_t d : shape) {
    if (ok && d >= 0 && a.shape(i) != d) ok = false;
    ++i;
  }
  if (!ok) {
    throw std::invalid_argument(field + ": expected shape " + ExpectedShapeText(shape) + ", got " +
                                ShapeText(a.shape(), a.ndim()));
  }
  if (finite) {
    const double* p = a.data();
    for (py::ssize_t k = 0; k < a.size(); ++k) {
      if (!std::isfinite(p[k])) {
        std::ostringstream s;
        s << field << "[" << k << "]: expected a finite value, got " << p[k];
        throw std::invalid_argument(s.str());
      }
    }
  }
  return a;
}

Vector6d Vector6Arg(py::handle obj, const std::string& field) {
  return FixedArg<Vector6d>(obj, field);
}
Vector3d Vector3Arg(py::handle obj, const std::string& field) {
  return FixedArg<Vector3d>(obj, field);
}
Matrix3d Matrix3Arg(py::handle obj, const std::string& field) {
  return FixedArg<Matrix3d>(obj, field);
}
Matrix6d Matrix6Arg(py::handle obj, const std::string& field) {
  return FixedArg<Matrix6d>(obj, field);
}
Matrix36d Matrix36Arg(py::handle obj, const std::string& field) {
  return FixedArg<Matrix36d>(obj, field);
}
Matrix4d Matrix4Arg(py::handle obj, const std::string& field) {
  return FixedArg<Matrix4d>(obj, field);
}

py::object JsonToPython(const nlohmann::json& j) {
  switch (j.type()) {
    case nlohmann::json::value_t::null:
    case nlohmann::json::value_t::discarded:
      return py::none();
    case nlohmann::json::value_t::boolean:
      return py::bool_(j.get<bool>());
    case nlohmann::json::value_t::number_integer:
      return py::int_(j.get<std::int64_t>());
    case nlohmann::json::value_t::number_unsigned:
      return py::int_(j.get<std::uint64_t>());
    case nlohmann::json::value_t::number_float:
      return py::float_(j.get<double>());
    case nlohmann::json::value_t::string:
      return py::str(j.get_ref<const std::string&>());
    case nlohmann::json::value_t::array: {
      py::list l;
      for (const nlohmann::json& e : j) l.append(JsonToPython(e));
      return l;
    }
    case nlohmann::json::value_t::object: {
      py::dict d;
      for (auto it = j.begin(); it != j.end(); ++it) d[py::str(it.key())] = JsonToPython(*it);
      return d;
    }
    case nlohmann::json::value_t::binary:
      break;
  }
  throw std::invalid_argument("json: a binary value has no Python form");
}

nlohmann::json PythonToJson(py::handle obj, const std::string& field) {
  if (obj.is_none()) return nullptr;
  if (py::isinstance<py::bool_>(obj)) return obj.cast<bool>();
  if (py::isinstance<py::int_>(obj)) return obj.cast<std::int64_t>();
  if (py::isinstance<py::float_>(obj)) return obj.cast<double>();
  if (py::isinstance<py::str>(obj)) return obj.cast<std::string>();
  if (py::isinstance<py::array>(obj)) return PythonToJson(obj.attr("tolist")(), field);
  if (py::hasattr(obj, "item") && py::hasattr(obj, "dtype")) {  // a numpy scalar
    return PythonToJson(obj.attr("item")(), field);
  }
  if (py::isinstance<py::dict>(obj)) {
    nlohmann::json j = nlohmann::json::object();
    for (auto [k, v] : obj.cast<py::dict>()) {
      if (!py::isinstance<py::str>(k)) throw std::invalid_argument(field + ": keys must be str");
      const std::string key = k.cast<std::string>();
      j[key] = PythonToJson(v, field + "." + key);
    }
    return j;
  }
  if (py::isinstance<py::list>(obj) || py::isinstance<py::tuple>(obj)) {
    nlohmann::json j = nlohmann::json::array();
    std::size_t i = 0;
    for (py::handle e : obj) j.push_back(PythonToJson(e, field + "[" + std::to_string(i++) + "]"));
    return j;
  }
  throw std::invalid_argument(field + ": expected a JSON-like value, got " +
                              std::string(py::str(py::type::of(obj).attr("__name__"))));
}

Model::Model(ur::UrModel model) : model_(std::move(model)), data_(model_) {}

}  // namespace lyapac::python
