#include "ur/barrier_measure.h"

#include <Eigen/Cholesky>
#include <algorithm>

#include "ur/fk_hessian.h"

namespace lyapac::ur {

double BarrierMeasure(const Ur10Data& data, Vector6d* grad) {
  if (grad) grad->setZero();
  const Matrix36d& J = data.J_position;
  const Matrix3d M = J * J.transpose();
  const Eigen::LLT<Matrix3d> llt(M);
  if (llt.info() != Eigen::Success) return 0.0;
  const Matrix3d M_inv = llt.solve(Matrix3d::Identity());
  const double trace = M_inv.trace();
  if (!(trace > 0.0)) return 0.0;
  const double h = 1.0 / trace;
  if (!grad) return h;
  // ∂h/∂q_i = 2 h² ⟨M⁻² J, ∂J/∂q_i⟩_F with (∂J/∂q_i)(a, j) = ∂²p_a/∂q_i∂q_j = H[a](i, j).
  const Matrix36d W = (M_inv * M_inv) * J;
  std::array<Matrix6d, kTaskDim> H;
  ComputePositionHessian(data, &H);
  for (int i = 0; i < kNumJoints; ++i) {
    double s = 0.0;
    for (int a = 0; a < kTaskDim; ++a) s += W.row(a).dot(H[a].row(i));
    (*grad)[i] = 2.0 * h * h * s;
  }
  return h;
}

void ComputePositionThirdDerivative(const Ur10Data& data,
                                    std::array<std::array<Matrix6d, kNumJoints>, kTaskDim>* D3) {
  for (int i = 0; i < kNumJoints; ++i) {
    const Vector3d z_i = data.R_Bi[i].col(2);
    for (int j = i; j < kNumJoints; ++j) {
      const Vector3d z_j = data.R_Bi[j].col(2);
      for (int k = j; k < kNumJoints; ++k) {
        // z_i × (z_j × J_k), i ≤ j ≤ k (barrier_measure.h), into all six orderings.
        const Vector3d d = z_i.cross(z_j.cross(Vector3d(data.J_position.col(k))));
        const int idx[6][3] = {{i, j, k}, {i, k, j}, {j, i, k}, {j, k, i}, {k, i, j}, {k, j, i}};
        for (const auto& p : idx) {
          for (int a = 0; a < kTaskDim; ++a) (*D3)[a][p[0]](p[1], p[2]) = d[a];
        }
      }
    }
  }
}

}  // namespace lyapac::ur
