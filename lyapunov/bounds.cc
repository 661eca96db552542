#include "lyapunov/bounds.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

namespace lyapac::lyapunov {

double ComparisonTolerance(double scale) {
  return 1e3 * std::numeric_limits<double>::epsilon() * std::max(1.0, scale);
}

double LyapunovValue(double e_sq, double ec_sq, double J, double gamma, double xi) {
  // (eq. 16): eᵀe + 2ΓJ + tr(e_c Ξ e_cᵀ)/2, and tr(e_c Ξ e_cᵀ) = Ξ‖e_c‖² for e_c ∈ R^m.
  return e_sq + 2.0 * gamma * J + 0.5 * xi * ec_sq;
}

double Bound21(const DesignConstants& c, double e_norm, double ue_norm, double J_norm,
               double D_norm) {
  const double nQ = c.norm_Q;
  const double first = -2.0 * e_norm * e_norm *
                       (c.gamma * nQ - 2.0 - 2.0 * nQ * nQ * D_norm * D_norm * J_norm * J_norm);
  const double second =
      4.0 * D_norm * D_norm * (c.phi_cM * c.phi_cM * c.sigma_M * c.sigma_M + c.eps_cM * c.eps_cM);
  const double third = -2.0 * c.gamma * c.norm_R * ue_norm * ue_norm;
  return first + second + third;
}

double Bound21Corrected(const DesignConstants& c, double lmin_Q, double lmin_R, double e_norm,
                        double ue_norm, double J_norm, double D_norm) {
  const double nQ = c.norm_Q;
  const double first =
      -2.0 * e_norm * e_norm *
      (0.5 * c.gamma * lmin_Q - 2.0 - 2.0 * nQ * nQ * D_norm * D_norm * J_norm * J_norm);
  const double second =
      4.0 * D_norm * D_norm * (c.phi_cM * c.phi_cM * c.sigma_M * c.sigma_M + c.eps_cM * c.eps_cM);
  return first + second - c.gamma * lmin_R * ue_norm * ue_norm;
}

double Bound25(const Matrix36d& J, const Matrix6d& R_inv, const Matrix3d& Q, double T,
               const Vector6d& ideal_costate, double e_norm, double ue_norm, double gamma,
               double norm_Q, double norm_R) {
  const Matrix36d D = T * T * J * R_inv;
  const Matrix3d A = Matrix3d::Identity() + D * J.transpose() * Q;
  Eigen::JacobiSVD<Matrix3d> svd(A);
  const double nA = svd.singularValues()(0);
  const double nD = SpectralNorm36(D);
  return 2.0 * e_norm * e_norm * nA * nA + 2.0 * nD * nD * ideal_costate.squaredNorm() -
         2.0 * gamma * (norm_Q * e_norm * e_norm + norm_R * ue_norm * ue_norm);
}

double Expansion24(const Matrix36d& J, const Matrix6d& R_inv, const Matrix3d& Q, double T,
                   const Vector3d& e, const Vector6d& ideal_costate, double xi, const Vector6d& e_c,
                   const Vector6d& delta_ec, const Vector3d& e_next, const Vector3d& G_minus_Gd,
                   double gamma, double psi) {
  const Matrix36d D = T * T * J * R_inv;
  const Vector3d a = (Matrix3d::Identity() + D * J.transpose() * Q) * e + D * ideal_costate;
  return a.squaredNorm() + (xi * e_c.dot(delta_ec) + 2.0 * e_next.dot(G_minus_Gd)) -
         2.0 * gamma * psi;
}

}  // namespace lyapac::lyapunov
