#pragma once
/// The task-space map x = f(q) the tracking problem is posed on, with exact first and second
/// derivatives. Ur10TaskMap is the arm (DH forward kinematics, analytic Jacobian, closed-form
/// Hessian from fk_hessian.h); AffineTaskMap is a fixed-Jacobian plant x = x0 + A (q − q_ref)
/// whose tracking problem is linear-quadratic and has a closed-form (Riccati) optimum.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <memory>
#include <string>

#include "ur/kinematics.h"
#include "ur/model.h"
#include "ur/types.h"

namespace lyapac::solvers {

/// Interface: f(q) ∈ R^3, J = ∂f/∂q ∈ R^{3×6}, H[a] = ∂²f_a/∂q² ∈ R^{6×6}. Implementations are
/// immutable and safe to call from several threads.
class TaskMap {
 public:
  virtual ~TaskMap() = default;
  /// x = f(q) [m] and J(q) [m/rad] at joint angles q [rad].
  virtual void Evaluate(const Vector6d& q, Vector3d* x, Matrix36d* J) const = 0;
  /// As Evaluate, plus the Hessian tensor H[a] = ∂²f_a/∂q² [m/rad²], a = 0..2.
  virtual void EvaluateSecondOrder(const Vector6d& q, Vector3d* x, Matrix36d* J,
                                   std::array<Matrix6d, kTaskDim>* H) const = 0;
  /// As Evaluate, plus the contraction H_w = Σ_a w_a ∂²f_a/∂q² with the weight w = A (f(q) − b)
  /// taken at the point (the state cost's Hessian term; A: 3×3, b: 3). The default contracts
  /// EvaluateSecondOrder's tensor; a map may form H_w without the tensor.
  virtual void EvaluateWeightedSecondOrder(const Vector6d& q, const Matrix3d& A, const Vector3d& b,
                                           Vector3d* x, Matrix36d* J, Matrix6d* H_w) const;
  /// Short human-readable name for reports ("ur10 (base)", "affine").
  virtual std::string name() const = 0;
};

/// The UR10 / UR10e TCP position in the model's reporting frame.
class Ur10TaskMap final : public TaskMap {
 public:
  /// Throws std::invalid_argument when the model is invalid (UrModel::IsValid).
  explicit Ur10TaskMap(ur::UrModel model);
  void Evaluate(const Vector6d& q, Vector3d* x, Matrix36d* J) const override;
  void EvaluateSecondOrder(const Vector6d& q, Vector3d* x, Matrix36d* J,
                           std::array<Matrix6d, kTaskDim>* H) const override;
  /// H_w by ComputeWeightedPositionHessian (fk_hessian.h): 6 cross and 21 dot products in place
  /// of the 21 cross products of the tensor and its contraction.
  void EvaluateWeightedSecondOrder(const Vector6d& q, const Matrix3d& A, const Vector3d& b,
                                   Vector3d* x, Matrix36d* J, Matrix6d* H_w) const override;
  std::string name() const override;
  const ur::UrModel& model() const { return model_; }

 private:
  // The calling thread's kinematics scratch, a copy of prototype_ made when this map last
  // changed on the thread (ScratchData in task_map.cc).
  ur::Ur10Data& Scratch() const;

  ur::UrModel model_;
  // Data made once: its constructor's cos/sin of the DH α's were a tenth of a Riccati iteration
  // (perf, solvers_benchmark); copying its 1.9 KB per call was a further 5 % of one.
  ur::Ur10Data prototype_;
  // Distinguishes maps for the per-thread scratch (an address may be reused by a new map).
  std::uint64_t id_;
};

/// x = x0 + A (q − q_ref): constant Jacobian A (3×6), zero Hessian.
class AffineTaskMap final : public TaskMap {
 public:
  /// Throws std::invalid_argument on non-finite entries.
  AffineTaskMap(const Matrix36d& A, const Vector3d& x0, const Vector6d& q_ref);
  void Evaluate(const Vector6d& q, Vector3d* x, Matrix36d* J) const override;
  void EvaluateSecondOrder(const Vector6d& q, Vector3d* x, Matrix36d* J,
                           std::array<Matrix6d, kTaskDim>* H) const override;
  std::string name() const override { return "affine"; }
  const Matrix36d& A() const { return A_; }

 private:
  Matrix36d A_;
  Vector3d x0_;
  Vector6d q_ref_;
};

}  // namespace lyapac::solvers
