#include "lyapunov/constants.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

namespace lyapac::lyapunov {

double SpectralNorm36(const Matrix36d& A) {
  // ‖A‖₂² = λ_max(A Aᵀ) (3×3, symmetric).
  const Matrix3d AAt = A * A.transpose();
  Eigen::SelfAdjointEigenSolver<Matrix3d> es(AAt, Eigen::EigenvaluesOnly);
  return std::sqrt(std::max(0.0, es.eigenvalues().maxCoeff()));
}

double GammaMin(double norm_Q, double K_J, double lambda_J) {
  return 2.0 * (1.0 + norm_Q * norm_Q * K_J * K_J * lambda_J * lambda_J) / norm_Q;
}

void ComputeUubRadii(DesignConstants* c) {
  const double num = 2.0 * c->K_J * c->K_J *
                     (c->phi_cM * c->phi_cM * c->sigma_M * c->sigma_M + c->eps_cM * c->eps_cM);
  // Denominator of (eq. 22) for e: Γ‖Q‖ − 2(1 + ‖Q‖²K_J²λ_J²) = ‖Q‖(Γ − Γ_min).
  const double den_e = c->gamma * c->norm_Q - 2.0 * (1.0 + c->norm_Q * c->norm_Q * c->K_J * c->K_J *
                                                               c->lambda_J * c->lambda_J);
  c->r_e = den_e > 0.0 ? std::sqrt(num / den_e) : std::numeric_limits<double>::infinity();
  const double den_u = c->gamma * c->norm_R;
  c->r_ue = den_u > 0.0 ? std::sqrt(num / den_u) : std::numeric_limits<double>::infinity();
}

nlohmann::json ToJson(const DesignConstants& c) {
  nlohmann::json j;
  j["sample_time_s"] = c.sample_time_s;
  j["xi"] = c.xi;
  j["hidden_units"] = c.hidden_units;
  j["lambda_J"] = c.lambda_J;
  j["lambda_J_sampled"] = c.lambda_J_sampled;
  j["lambda_J_argmax_rad"] =
      std::vector<double>(c.lambda_J_argmax.data(), c.lambda_J_argmax.data() + 6);
  j["lambda_J_evaluations"] = c.lambda_J_evaluations;
  j["norm_Q"] = c.norm_Q;
  j["norm_R"] = c.norm_R;
  j["norm_R_inv"] = c.norm_R_inv;
  j["K_J"] = c.K_J;
  j["D_bound"] = c.K_J;
  j["sigma_M"] = c.sigma_M;
  j["rho_M"] = c.rho_M;
  j["phi_cM"] = c.phi_cM;
  j["eps_cM"] = c.eps_cM;
  j["critic_bound_method"] = c.critic_bound_method;
  j["critic_bound_note"] = c.critic_bound_note;
  j["gamma_min"] = c.gamma_min;
  j["gamma"] = c.gamma;
  j["r_e_m"] = c.r_e;
  j["r_ue_rad_s"] = c.r_ue;
  return j;
}

DesignConstants DesignConstantsFromJson(const nlohmann::json& j) {
  auto get = [&j](const char* k) -> const nlohmann::json& {
    if (!j.contains(k)) throw std::invalid_argument(std::string("constants.") + k + ": missing");
    return j.at(k);
  };
  DesignConstants c;
  c.sample_time_s = get("sample_time_s");
  c.xi = get("xi");
  c.hidden_units = get("hidden_units");
  c.lambda_J = get("lambda_J");
  c.lambda_J_sampled = get("lambda_J_sampled");
  const auto q = get("lambda_J_argmax_rad").get<std::vector<double>>();
  for (int i = 0; i < 6 && i < static_cast<int>(q.size()); ++i) c.lambda_J_argmax[i] = q[i];
  c.lambda_J_evaluations = get("lambda_J_evaluations");
  c.norm_Q = get("norm_Q");
  c.norm_R = get("norm_R");
  c.norm_R_inv = get("norm_R_inv");
  c.K_J = get("K_J");
  c.sigma_M = get("sigma_M");
  c.rho_M = get("rho_M");
  c.phi_cM = get("phi_cM");
  c.eps_cM = get("eps_cM");
  c.critic_bound_method = get("critic_bound_method");
  c.critic_bound_note = get("critic_bound_note");
  c.gamma_min = get("gamma_min");
  c.gamma = get("gamma");
  // r_e may be +inf, which JSON stores as null: recompute from the other fields.
  ComputeUubRadii(&c);
  return c;
}

double UubRadiusFromDesignConstants(const std::string& json_text, double sample_time_s) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(json_text);
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument(std::string("--uub-from: expected JSON, got a parse error: ") +
                                e.what());
  }
  const nlohmann::json& c = j.is_object() && j.contains("constants") ? j["constants"] : j;
  if (!c.is_object() || !c.contains("r_e_m") || !c.contains("sample_time_s")) {
    throw std::invalid_argument(
        "--uub-from: expected design constants with r_e_m and sample_time_s (the 'constants' "
        "block of a lyapac verify run)");
  }
  if (!c["sample_time_s"].is_number()) {
    throw std::invalid_argument("--uub-from: constants.sample_time_s: expected a number");
  }
  const double T = c["sample_time_s"].get<double>();
  if (std::abs(T - sample_time_s) > 1e-12) {
    throw std::invalid_argument(
        "--uub-from: constants.sample_time_s: expected the robot period " +
        std::to_string(sample_time_s) + " s, got " + std::to_string(T) +
        " s (run lyapac verify with --set sample_time_s=" + std::to_string(sample_time_s) + ")");
  }
  if (c["r_e_m"].is_null()) {
    throw std::invalid_argument(
        "--uub-from: constants.r_e_m is infinite (Gamma <= Gamma_min): eq. 22 gives no finite "
        "UUB radius to monitor");
  }
  if (!c["r_e_m"].is_number() || !(c["r_e_m"].get<double>() >= 0.0) ||
      !std::isfinite(c["r_e_m"].get<double>())) {
    throw std::invalid_argument("--uub-from: constants.r_e_m: expected a finite radius >= 0");
  }
  return c["r_e_m"].get<double>();
}

DesignConstants DesignConstantsFromVerifyJson(const std::string& json_text, double sample_time_s) {
  UubRadiusFromDesignConstants(json_text, sample_time_s);  // parse, layout, T and r_e checks
  const nlohmann::json j = nlohmann::json::parse(json_text);
  const nlohmann::json& c = j.contains("constants") ? j["constants"] : j;
  try {
    return DesignConstantsFromJson(c);
  } catch (const std::exception& e) {
    // DesignConstantsFromJson names the field; nlohmann names a type mismatch.
    throw std::invalid_argument(std::string("--uub-from: ") + e.what());
  }
}

}  // namespace lyapac::lyapunov
