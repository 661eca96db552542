#pragma once
// JSON helpers of the lyapac::testing checks (library-private: not installed as API, but
// self-contained). Vectors are JSON arrays of doubles, matrices arrays of rows.

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

namespace lyapac::bounds::detail_json {

/// An Eigen vector or matrix as a JSON array (rows of a matrix as arrays).
template <typename Derived>
nlohmann::json ToJson(const Eigen::MatrixBase<Derived>& m) {
  nlohmann::json out = nlohmann::json::array();
  if (m.cols() == 1) {
    for (Eigen::Index i = 0; i < m.rows(); ++i) out.push_back(m(i, 0));
    return out;
  }
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index j = 0; j < m.cols(); ++j) row.push_back(m(i, j));
    out.push_back(row);
  }
  return out;
}

/// A fixed-size vector from a JSON array; throws std::invalid_argument naming `what`.
template <typename Vector>
Vector VectorFromJson(const nlohmann::json& j, const std::string& what) {
  Vector v;
  if (!j.is_array() || static_cast<Eigen::Index>(j.size()) != v.size()) {
    throw std::invalid_argument(what + ": expected an array of " + std::to_string(v.size()) +
                                " numbers, got " + j.dump());
  }
  for (Eigen::Index i = 0; i < v.size(); ++i) v(i) = j[static_cast<std::size_t>(i)].get<double>();
  return v;
}

/// The parsed file; throws std::invalid_argument "cannot read" / "not JSON".
nlohmann::json ReadJsonFile(const std::string& file);
/// j[key]; throws std::invalid_argument naming the file and the missing field.
const nlohmann::json& Field(const nlohmann::json& j, const char* key, const std::string& file);

}  // namespace lyapac::bounds::detail_json
