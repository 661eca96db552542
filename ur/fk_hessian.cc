#include "ur/fk_hessian.h"

#include <Eigen/Eigenvalues>
#include <cmath>

namespace lyapac::ur {

void ComputePositionHessian(const ur::Ur10Data& data, std::array<Matrix6d, kTaskDim>* H) {
  for (int j = 0; j < kNumJoints; ++j) {
    const Vector3d J_j = data.J_position.col(j);
    for (int i = 0; i <= j; ++i) {
      const Vector3d z_i = data.R_Bi[i].col(2);
      const Vector3d h = z_i.cross(J_j);  // ∂²p/∂q_i∂q_j, i ≤ j (fk_hessian.h)
      for (int a = 0; a < kTaskDim; ++a) {
        (*H)[a](i, j) = h[a];
        (*H)[a](j, i) = h[a];
      }
    }
  }
}

void ComputeWeightedPositionHessian(const ur::Ur10Data& data, const Eigen::Ref<const Vector3d>& w,
                                    Matrix6d* H_w) {
  // wᵀ(z_i × J_j) = J_j · (w × z_i): one cross product per i, one dot product per (i, j).
  for (int i = 0; i < kNumJoints; ++i) {
    const Vector3d w_cross_z = w.cross(data.R_Bi[i].col(2));
    for (int j = i; j < kNumJoints; ++j) {
      const double v = w_cross_z.dot(data.J_position.col(j));
      (*H_w)(i, j) = v;
      (*H_w)(j, i) = v;
    }
  }
}

double PositionSigmaMinGradient(const ur::Ur10Data& data, Vector6d* grad) {
  const auto& J = data.J_position;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
  es.computeDirect(J * J.transpose());
  const double lambda = es.eigenvalues()[0];  // ascending
  grad->setZero();
  if (!(lambda > 0.0)) return 0.0;
  const Vector3d v = es.eigenvectors().col(0);
  Matrix6d H_v;
  ComputeWeightedPositionHessian(data, v, &H_v);
  const double sigma = std::sqrt(lambda);
  grad->noalias() = H_v * (J.transpose() * v);  // ½∇λ
  *grad /= sigma;
  return sigma;
}

}  // namespace lyapac::ur
