#include "solvers/task_map.h"

#include <atomic>
#include <optional>
#include <stdexcept>

#include "ur/fk_hessian.h"
#include "ur/kinematics.h"

namespace lyapac::solvers {

void TaskMap::EvaluateWeightedSecondOrder(const Vector6d& q, const Matrix3d& A, const Vector3d& b,
                                          Vector3d* x, Matrix36d* J, Matrix6d* H_w) const {
  std::array<Matrix6d, kTaskDim> H;
  EvaluateSecondOrder(q, x, J, &H);
  const Vector3d w = A * (*x - b);
  H_w->setZero();
  for (int a = 0; a < kTaskDim; ++a) *H_w += w[a] * H[a];
}

namespace {
const ur::UrModel& Validated(const ur::UrModel& model) {
  std::string why;
  if (!model.IsValid(&why)) throw std::invalid_argument(why);
  return model;
}

std::atomic<std::uint64_t> next_map_id{1};
}  // namespace

Ur10TaskMap::Ur10TaskMap(ur::UrModel model)
    : model_(std::move(model)), prototype_(Validated(model_)), id_(next_map_id++) {}

// Ur10Data is fixed-size (no heap). ComputeKinematics overwrites every q-dependent field (frames,
// TCP pose, both Jacobians) and only reads the model constants (cos/sin α, joint origins) that
// the copy of prototype_ brought, so a thread's scratch serves every call of the map on that
// thread; another map's call on the thread re-copies its own prototype. The map stays immutable
// and safe to call from several threads (one scratch per thread).
ur::Ur10Data& Ur10TaskMap::Scratch() const {
  thread_local std::optional<ur::Ur10Data> data;
  thread_local std::uint64_t owner = 0;
  if (owner != id_) {
    data.emplace(prototype_);
    owner = id_;
  }
  return *data;
}

void Ur10TaskMap::Evaluate(const Vector6d& q, Vector3d* x, Matrix36d* J) const {
  ur::Ur10Data& data = Scratch();
  ur::ComputeKinematics(model_, q, &data);
  *x = data.p_BE;
  *J = data.J_position;
}

void Ur10TaskMap::EvaluateSecondOrder(const Vector6d& q, Vector3d* x, Matrix36d* J,
                                      std::array<Matrix6d, kTaskDim>* H) const {
  ur::Ur10Data& data = Scratch();
  ur::ComputeKinematics(model_, q, &data);
  *x = data.p_BE;
  *J = data.J_position;
  ur::ComputePositionHessian(data, H);
}

void Ur10TaskMap::EvaluateWeightedSecondOrder(const Vector6d& q, const Matrix3d& A,
                                              const Vector3d& b, Vector3d* x, Matrix36d* J,
                                              Matrix6d* H_w) const {
  ur::Ur10Data& data = Scratch();
  ur::ComputeKinematics(model_, q, &data);
  *x = data.p_BE;
  *J = data.J_position;
  const Vector3d w = A * (data.p_BE - b);
  ur::ComputeWeightedPositionHessian(data, w, H_w);
}

std::string Ur10TaskMap::name() const {
  return std::string(ur::ToString(model_.type)) + " (" + std::string(ur::ToString(model_.frame)) +
         ")";
}

AffineTaskMap::AffineTaskMap(const Matrix36d& A, const Vector3d& x0, const Vector6d& q_ref)
    : A_(A), x0_(x0), q_ref_(q_ref) {
  if (!A_.allFinite() || !x0_.allFinite() || !q_ref_.allFinite()) {
    throw std::invalid_argument("AffineTaskMap: expected finite A, x0 and q_ref, got non-finite");
  }
}

void AffineTaskMap::Evaluate(const Vector6d& q, Vector3d* x, Matrix36d* J) const {
  x->noalias() = A_ * (q - q_ref_);
  *x += x0_;
  *J = A_;
}

void AffineTaskMap::EvaluateSecondOrder(const Vector6d& q, Vector3d* x, Matrix36d* J,
                                        std::array<Matrix6d, kTaskDim>* H) const {
  Evaluate(q, x, J);
  for (auto& h : *H) h.setZero();
}

}  // namespace lyapac::solvers
