#pragma once
/// Nominal floating-point operation counts (one add or one multiply = 1 flop; divisions count 1;
/// exp, sin, cos are not counted) of what each benchmark computes. Dense factorisations use the
/// leading terms of Golub & Van Loan, "Matrix Computations" (4th ed.), Table 5.5.1 / Sec. 8.3:
/// they are the work of the algorithm as written, not hardware-counted instructions, so the
/// GFLOP/s in bench.md says how well each method uses the machine, and the time ratios (not the
/// flop ratios) are what compare methods.

namespace lyapac::bench::flops {

inline double Gemm(double m, double n, double k) { return 2.0 * m * n * k; }  ///< (m×k)(k×n)
/// Householder QR with column pivoting of an r×c matrix (r ≥ c: 2rc² − 2c³/3; r < c: the
/// transpose count 2cr² − 2r³/3).
inline double ColPivQr(double r, double c) {
  return r >= c ? 2.0 * r * c * c - 2.0 * c * c * c / 3.0 : 2.0 * c * r * r - 2.0 * r * r * r / 3.0;
}
/// Eigen's CompleteOrthogonalDecomposition of an r×c matrix of rank k followed by
/// pseudoInverse() (= solve(I_r)): the QR, the trapezoid-to-triangle step (≈ 4k²c), Q applied to
/// I_r with k reflectors (4krr) and Z applied to the c×r result (4k(c−k)r).
inline double CodPseudoInverse(double r, double c, double k) {
  return ColPivQr(r, c) + 4.0 * k * k * c + 4.0 * k * r * r + 4.0 * k * (c - k) * r;
}
/// Eigen's JacobiSVD of an N×N matrix, then V diag(1/σ) Uᵀ. The Jacobi sweeps are not counted:
/// their work depends on the data (on the block-diagonal, rank-m 𝔖 most rotations are skipped),
/// so this is a lower bound: V·diag (N²) and the product with Uᵀ (2N³).
inline double SvdPseudoInverse(double N) { return N * N + 2.0 * N * N * N; }

/// CholeskySolveIfWellConditioned (controller/linalg.h) on an N×N system with one right-hand
/// side: LLT (N³/3), det from the diagonal (2N), tr^(N−1) (N), the two triangular solves (2N²).
/// The structured laws take this path unless the system is nearly singular.
inline double CholeskySolve(double N) { return N * N * N / 3.0 + 3.0 * N + 2.0 * N * N; }
/// JacobianPseudoInverse away from singularities: J Jᵀ (108), trace, determinant and
/// closed-form inverse of the 3×3 (≈ 50), Jᵀ(J Jᵀ)⁻¹ (108).
inline double JacobianPinv() { return Gemm(3, 3, 6) + 50 + Gemm(6, 3, 3); }

/// Literal output-layer step: ∇_o = I_m ⊗ σᵀ (m·m·h multiplications, zeros included),
/// 𝔖 = 2∇ᵀ∇ (a (hm)×m×(hm) product), ∇ᵀΔe_c, the pseudo-inverse of 𝔖, 𝔖⁺(∇ᵀΔe_c).
inline double OutputLiteralSForm(int h, int m, bool svd) {
  const double N = double(h) * m;
  const double pinv = svd ? SvdPseudoInverse(N) : CodPseudoInverse(N, N, m);
  return double(m) * m * h + Gemm(N, N, m) + Gemm(N, 1, m) + pinv + Gemm(N, 1, N) + N;
}
/// Structured output-layer step ΔW_co = σ Δe_cᵀ/‖σ‖²: ‖σ‖² (2h), 1/‖σ‖² (1), the scaled
/// outer product (m + hm) and the accumulation (hm).
inline double OutputStructured(int h, int m) { return 2.0 * h + 1 + m + 2.0 * h * m; }

/// Literal ∇_i = W_coᵀ diag(σ') (I_h ⊗ eᵀ): the Kronecker product (h·h·n multiplications) and,
/// as critic_law_literal.cc evaluates it, (m×h)(h×h) with a dense diagonal then (m×h)(h×nh).
inline double InputGradientLiteral(int h, int m, int n) {
  return double(h) * h * n + Gemm(m, h, h) + Gemm(m, double(n) * h, h);
}
/// Literal input-layer step with 𝔖_i = 2∇_iᵀ∇_i (nh × nh) pseudo-inverted.
inline double InputLiteralSForm(int h, int m, int n, bool svd) {
  const double N = double(n) * h;
  const double pinv = svd ? SvdPseudoInverse(N) : CodPseudoInverse(N, N, m);
  return InputGradientLiteral(h, m, n) + Gemm(N, N, m) + Gemm(N, 1, m) + pinv + Gemm(N, 1, N) + N;
}
/// Literal input-layer step with ∇_i⁺ (m × nh) computed directly (dense minimum norm).
inline double InputLiteralMinNorm(int h, int m, int n) {
  const double N = double(n) * h;
  return InputGradientLiteral(h, m, n) + CodPseudoInverse(m, N, m) + Gemm(N, 1, m);
}
/// Dense minimum-norm output-layer step ∇_o⁺ Δe_c, ∇_o (m × hm) pseudo-inverted directly.
inline double OutputLiteralMinNorm(int h, int m) {
  const double N = double(h) * m;
  return double(m) * m * h + CodPseudoInverse(m, N, m) + Gemm(N, 1, m);
}
/// Structured input-layer step: M = W_coᵀ diag(σ') (hm), M Mᵀ (m×h×m), the Cholesky solve
/// y = (MMᵀ)⁻¹Δe_c, v = Mᵀy, ΔW_ci = e vᵀ/‖e‖² (norm, scale, outer product, accumulation).
inline double InputStructured(int h, int m, int n) {
  return double(h) * m + Gemm(m, m, h) + CholeskySolve(m) + Gemm(h, 1, m) + 2.0 * n + 1 + n +
         2.0 * n * h;
}

/// FK + geometric Jacobian as ur10/kinematics.cc computes them: per joint the DH rotation (4),
/// the link offset (2), p += R·p_i (18), R·R_i (45); the tool (63); per joint r = p − p_i and
/// z × r (12). 12 sin/cos are not counted.
inline double FkJacobian() { return 6.0 * (1 + 4 + 2 + 18 + 45) + 63 + 6.0 * 12; }
/// FK alone.
inline double Fk() { return 6.0 * (1 + 4 + 2 + 18 + 45) + 63; }

/// One actor-critic control step (KinematicController::Step with ActorCriticController, the
/// Lyapunov law realised jointly, feed-forward from the previous Jacobian), term by term:
/// FK + Jacobian; u_d = J⁺G/T (JacobianPinv, J⁺G, /T);
/// e, G; actor and two critic evaluations (W_iᵀe 6h, sigmoid and derivative 4h, W_oᵀs 12h);
/// speed limits (12); e(k+1) (45) and ψ (≈ 110); targets λ, u* (≈ 140) and e_c (6);
/// G − G_d (≈ 40); Δe_c (≈ 25); M (6h); ‖σ‖², ‖e‖²; A = ‖σ‖²I + ‖e‖² M Mᵀ (72h + 72);
/// the 6×6 Cholesky solve for y; ΔW_co = σyᵀ (12h); Mᵀy (12h); ΔW_ci = e(Mᵀy)ᵀ (6h);
/// W += ΔW (9h); the actor gradient step (≈ 32h); the two weight norms (36h). exp is not counted.
inline double ControlStep(int h) {
  const double fk = FkJacobian();
  const double feedforward = JacobianPinv() + Gemm(6, 1, 3) + 6;
  const double nets = 3.0 * (6.0 * h + 4.0 * h + 12.0 * h);
  const double plant = 6 + 12 + 45 + 110 + 140 + 6 + 40;
  const double critic = 25 + 6.0 * h + 2.0 * h + 6 + 72.0 * h + 72 + CholeskySolve(6) + 12.0 * h +
                        12.0 * h + 6.0 * h + 9.0 * h;
  const double actor = 32.0 * h + 36.0 * h;
  return fk + feedforward + nets + plant + critic + actor;
}

}  // namespace lyapac::bench::flops
