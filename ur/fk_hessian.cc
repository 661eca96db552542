#include "solvers/fk_hessian.h"

namespace lyapac::solvers {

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

}  // namespace lyapac::solvers
