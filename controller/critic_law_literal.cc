#include "controller/critic_law_literal.h"

#include <unsupported/Eigen/KroneckerProduct>

namespace lyapac::controller::literal {

Eigen::MatrixXd Kronecker(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, KronMethod method) {
  if (method == KronMethod::kEigenUnsupported) return Eigen::kroneckerProduct(A, B).eval();
  Eigen::MatrixXd K(A.rows() * B.rows(), A.cols() * B.cols());
  for (Eigen::Index i = 0; i < A.rows(); ++i)
    for (Eigen::Index j = 0; j < A.cols(); ++j)
      K.block(i * B.rows(), j * B.cols(), B.rows(), B.cols()) = A(i, j) * B;
  return K;
}

Eigen::MatrixXd OutputGradient(const HiddenVector& s, KronMethod method) {
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(kNumJoints, kNumJoints);
  return Kronecker(I, Eigen::MatrixXd(s.transpose()), method);
}

Eigen::MatrixXd InputGradient(const Network& critic, const NetworkEval& eval, const Vector3d& e,
                              KronMethod method) {
  const int h = critic.hidden();
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(h, h);
  const Eigen::MatrixXd dZ = Kronecker(I, Eigen::MatrixXd(e.transpose()), method);  // h × nh
  const Eigen::MatrixXd Wo = critic.W_out;
  const Eigen::MatrixXd D = eval.ds.asDiagonal();
  return Wo.transpose() * D * dZ;
}

Eigen::MatrixXd PseudoInverse(const Eigen::MatrixXd& A, PinvMethod method) {
  if (method == PinvMethod::kCompleteOrthogonal) {
    return Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd>(A).pseudoInverse();
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const auto& sv = svd.singularValues();
  const double tol = std::numeric_limits<double>::epsilon() * std::max(A.rows(), A.cols()) *
                     (sv.size() ? sv[0] : 0.0);
  Eigen::VectorXd inv = sv;
  for (Eigen::Index i = 0; i < sv.size(); ++i) inv[i] = sv[i] > tol ? 1.0 / sv[i] : 0.0;
  return svd.matrixV() * inv.asDiagonal() * svd.matrixU().transpose();
}

Eigen::VectorXd SFormStep(const Eigen::MatrixXd& grad, const Vector6d& delta_ec, double factor,
                          PinvMethod method) {
  const Eigen::MatrixXd S = 2.0 * grad.transpose() * grad;
  const Eigen::VectorXd rhs = grad.transpose() * delta_ec;
  return factor * (PseudoInverse(S, method) * rhs);
}

Eigen::VectorXd MinNormStep(const Eigen::MatrixXd& grad, const Vector6d& delta_ec,
                            PinvMethod method) {
  return PseudoInverse(grad, method) * delta_ec;
}

void UnstackJointStep(const Eigen::VectorXd& step, int h, OutputWeights* dW_out,
                      InputWeights* dW_in) {
  dW_out->resize(h, kNumJoints);
  dW_in->resize(kTaskDim, h);
  *dW_out = Eigen::Map<const Eigen::MatrixXd>(step.data(), h, kNumJoints);
  *dW_in = Eigen::Map<const Eigen::MatrixXd>(step.data() + h * kNumJoints, kTaskDim, h);
}

Eigen::VectorXd Lemma1Rhs(const Eigen::MatrixXd& A, const Eigen::VectorXd& B, KronMethod method) {
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(A.cols(), A.cols());
  const Eigen::Map<const Eigen::VectorXd> vecA(A.data(), A.size());
  return Kronecker(I, Eigen::MatrixXd(B.transpose()), method) * vecA;
}

}  // namespace lyapac::controller::literal
