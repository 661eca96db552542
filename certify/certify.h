#pragma once
/// `lyapac certify`: a proof by interval arithmetic with outward rounding (certify/interval.h)
/// that the verified controller's one-step Lyapunov filter (controller/lyapunov_filter.h) makes
/// the true V(e) = ½‖Lᵀe‖² decrease, ΔV = V(e(k+1)) − V(e(k)) < 0 with e(k+1) from the FK at
/// q + T u, at every state of a stated region with ‖e‖ ≥ ρ_b, for ANY actor output: the filter's
/// guarantee does not depend on the network weights. Not in the paper (docs/design.md "The
/// certificate and its proof obligations"; "The verified controller"). Notation as in
/// lyapunov_filter.h: y = ‖Lᵀe‖, b = max(√(1 − α) y, b_f), β = b (1 − margin_rel) − margin_abs, c_f
/// the filter's c, g(u) = ‖Au − d‖² + 2 c_f β ‖u‖² − β².
///
/// Obligations:
///  (P0) constants, each bounded rigorously and recorded with how: H_rig, c_rig = ½T²H_rig√λ_max,
///       λ_min, λ_max of L Lᵀ (interval Cholesky), G_max, the reference speed and acceleration
///       bounds, qd_min = min_j q̇_max,j, U_box² = Σ q̇_max,j², and b_f < √λ_min ρ_b.
///  (P1) the certified region: branch and bound over joints 2…5 (and 6 when the tool is off the
///       joint-6 axis; σ_min does not depend on joint 1, a base rotation); a box is proved when
///       σ_min(J) ≥ σ_min(J_mid) − ‖J − J_mid‖_F ≥ s (Weyl, σ_min(J_mid) ≥ t from an interval
///       Cholesky of J_mid J_midᵀ − t² I), excluded when its midpoint has σ_min < s, else
///       undecided. The region is, by definition, the union of the proved leaves (a sound inner
///       approximation of {q in the box : σ_min ≥ s}); excluded and undecided leaves are not
///       failures. The tree follows the scenario's run: beyond base_depth a box is bisected only
///       when it holds a state of the run (seeds; branch_and_bound.h): outside the ball the
///       decrease needs the region, inside it the ball's invariance does.
///  (P2) for y ∈ [0, √λ_max E] in leaves, each with a κ ∈ (0, 1]: the candidate
///       u_c = J⁺(G + κe)/T (‖Au_c − d‖ = (1 − κ) y) has ‖u_c‖ ≤ U = (G_max + κ y/√λ_min)/(T s)
///       ≤ qd_min and F(y) = (1 − κ)² y² + 2 c_f β U² − β² < 0. Evaluated as F(y)/y² on leaves
///       with y_lo > 0 (the same sign; the terms (1 − κ)² and (β/y)² then barely depend on y, so
///       the interval evaluation is tight) and as F(y) on the leaf at 0. Hence the filter's
///       phase-I point meets g ≤ 0 and its output u has g(u) ≤ 0.
///  (P3) g(u) ≤ 0 ⇒ ‖Au − d‖ + c_f‖u‖² ≤ β, and for the true plant ‖Lᵀe(k+1)‖ ≤ D(y) =
///       β + m_act + (c_rig − c_f)⁺ U_box²; D(y) − y is convex piecewise linear, so D(y) < y on
///       each leaf (clipped to y ≥ y_ρ = √λ_min ρ_b) follows from its end points. With an
///       actuator (q(k+1) = q(k) + T u_s + w, |w_j| ≤ w̄, u_s the filter's command rounded to the
///       grid of q), β is the filter's, reduced by m_act = margin_actuator, and (P0) checks that
///       m_act covers m_w + m_q computed with H_rig, c_rig and a rigorous J̄ (lyapunov_filter.h
///       "The actuator"): the rounding and every w ∈ W are inside the proof.
/// The floating-point evaluation of the filter itself is covered by its margins (its header's
/// claim, not re-proved here).

#include <cstdint>
#include <string>

#include "certify/branch_and_bound.h"
#include "certify/interval_kinematics.h"
#include "controller/lyapunov_filter.h"
#include "controller/spec.h"
#include "controller/trajectory.h"
#include "lyapunov/certificate.h"
#include "ur/model.h"

namespace lyapac::certify {

/// One state of a closed-loop run (a seed of (P1) and a point of the run coverage): the state
/// the filter acted on at t (behind a latency, the predicted q̂ and ‖ê‖; StepOutput::q_pred),
/// and the measured ‖e(t)‖ (the run's time to the certified rate's target).
struct RunState {
  double t = 0.0;
  Vector6d q = Vector6d::Zero();
  double e_norm = 0.0;
  /// Measured ‖e‖; negative: e_norm (no prediction).
  double measured_e_norm = -1.0;
  double measured() const { return measured_e_norm >= 0.0 ? measured_e_norm : e_norm; }
};

/// Everything the proof depends on.
struct CertifyProblem {
  ur::UrModel model;
  controller::LyapunovFilterConstants filter;
  Vector6d q_min_rad = Vector6d::Zero();  ///< joint box
  Vector6d q_max_rad = Vector6d::Zero();
  double sigma_min_m = 0.0;  ///< s [m/rad]
  double error_max_m = 0.0;  ///< E [m]
  controller::TrajectoryOptions reference;
  double duration_s = 20.0;  ///< for a sampled G_max (reference types other than the ellipse)
  /// The scenario's ac-certified run (seeds and run coverage); empty: no seeds, no runs.
  std::vector<RunState> run;
  std::string run_controller = "ac-certified";
};

struct CertifyOptions {
  BranchAndBoundOptions joints;  ///< (P1) budgets, threads and shard
  int y_max_depth = 50;          ///< (P2), (P3): deepest bisection of [0, y_max]
  long long y_max_leaves = 200000;
  std::string git_revision = "unknown";  ///< recorded as is (reports::GitRevision())
  /// q sampled from the joint box for the region's share of its regular volume
  /// (Certificate::volume; 0: not sampled), with their seed.
  long long volume_samples = 20000;
  std::uint64_t volume_seed = 1;
  /// m ≥ 0 [rad]: besides each run state q, the seeds q ± m e_j (every joint j), so that the
  /// leaves a live run a little off the offline one passes through are refined too (a live run
  /// after a restart from rest ran 1.7e-3 rad off it into an undecided neighbour of the tube).
  /// Only where the search refines: no proof depends on it. 0: the run states alone.
  double seed_margin_rad = 0.0;
  bool IsValid(std::string* why) const;
};

/// The problem of a run's controller with a Lyapunov filter: the run's model, the filter that
/// controller builds (T, Q, R of the run, its options section), the region, the reference, and
/// the controller's closed-loop run (controller::Simulate over duration_s from q0). Throws
/// std::invalid_argument naming the field (the filter's constructor's messages), or when the
/// controller has no Lyapunov filter.
CertifyProblem ProblemOf(const controller::RunSpec& run, const lyapunov::RegionSpec& region,
                         const std::string& controller = "ac-certified");

/// Runs (P0)–(P3). Never throws for an outcome (holds false, first_failure filled); throws
/// std::invalid_argument naming the field for invalid problem data or options.
lyapunov::Certificate Certify(const CertifyProblem& problem, const CertifyOptions& options);

/// Derives holds, first_failure (a P0 failure already there is kept), the statement and the
/// invariant-ball flag from the leaves and constants of c (so a merge concludes as Certify), and
/// samples c->volume (its samples and seed as set) over the leaves.
void ConcludeCertificate(lyapunov::Certificate* c);

/// The region's share of the joint box (lyapunov::RegionVolume): `samples` q uniform in the box
/// from `seed` (53-bit uniforms of mt19937_64: the same draws on every standard library).
lyapunov::RegionVolume SampleRegionVolume(const lyapunov::Certificate& c, long long samples,
                                          std::uint64_t seed);

/// Merges shards of one certificate (same problem and budgets, disjoint subtrees covering all):
/// the result equals the unsharded certificate except wall_time_s (the sum). Throws
/// std::invalid_argument when they do not fit together.
lyapunov::Certificate MergeCertificates(const std::vector<lyapunov::Certificate>& shards);

// Building blocks, shared with the tests (the re-check, certify/certify_check.h, has its own).

/// Joints that are bisected (1…4, and 5 unless the TCP is on the joint-6 axis) and those held
/// fixed at 0 (σ_min(J_pos) does not depend on them).
void JointSplitPlan(const ur::UrModel& model, std::vector<int>* branched, std::vector<int>* fixed);
/// The (P1) root box: the region's intervals on branched joints, the point 0 on fixed ones.
Box JointRootBox(const Vector6d& q_min, const Vector6d& q_max, const std::vector<int>& fixed);
/// (P1) on one box: proved if the rigorous lower bound of σ_min ≥ s (data[0] = the bound),
/// excluded if the float σ_min at the box midpoint is < s (data[1]), else split.
BoxResult EvaluateJointBox(const ur::UrModel& model, const Box& box, double s);
/// Rigorous lower bound of σ_min(J_pos(q)) over the box (0 when nothing can be said).
double SigmaMinLowerBound(const ur::UrModel& model, const Box& box);
/// (P1) with the filter's singularity barrier (h_min > s², checked in P0): proved if the
/// rigorous lower bound of σ_min ≥ s (data[0]), if an interval Cholesky of VᵀMV − s²(1 + δ)I
/// confirms it in the eigenbasis V of M = JJᵀ at the midpoint (certify.cc), or if h's lower
/// bound over the box is ≥ s² (1 +
/// 10⁻¹²) (σ_min² ≥ h; data[0] then the larger of the two bounds), below the barrier if h's upper
/// bound (data[2]) times (1 + 10⁻¹²) is < h_min (h by the enclosure of BarrierUpperBound), else
/// split — never excluded: the tree resolves the whole box, so that every q with h(q) ≥ h_min ends
/// in a proved leaf. The factor covers the base rotation's rounding, as the held joint 1 is held at
/// 0 (h does not depend on a base rotation; the model's R differs from a rotation by ~10⁻¹⁶).
BoxResult EvaluateJointBoxBarrier(const ur::UrModel& model, const Box& box, double s, double h_min);
/// Rigorous upper bound of h(q) = 1/tr((J_pos J_posᵀ)⁻¹) over the box: the smaller of the
/// interval jets' enclosure (certify/interval_barrier.h) and the mean-value form h(q_m) +
/// Σ_j ∂_j h(box) (q_j − q_m,j) around the midpoint q_m; +inf when neither is defined.
double BarrierUpperBound(const ur::UrModel& model, const Box& box);
/// True when every symmetric matrix in the interval matrix (upper triangle used) is positive
/// definite: the interval Cholesky factorisation has positive pivots.
bool IntervalCholeskyPositive(const IMat3& M);

/// The certified rate (lyapunov::CertifiedRate) of a recorded run from its entry into the region,
/// with the run's own time to ‖e‖ < 1 cm for comparison.
lyapunov::CertifiedRate CertifiedRateOf(const lyapunov::Certificate& c,
                                        const lyapunov::RunCoverage& coverage,
                                        const std::vector<RunState>& run);
/// The run's coverage by the certificate's region (lyapunov::RunCoverage): per step with q in
/// the region, 'b' with ‖e‖ < ρ_b, 'r' with ‖e‖ ≤ E; '-' otherwise.
lyapunov::RunCoverage RunCoverageOf(const lyapunov::Certificate& c, const std::string& controller,
                                    const std::vector<RunState>& run);

/// Rigorous λ_min lower and λ_max upper bounds of L Lᵀ; false when Cholesky cannot confirm.
bool EigenBoundsOfLLt(const Matrix3d& L, double* lambda_min_lower, double* lambda_max_upper);
/// H_rig: upper bound of ‖D²f(q)[v, v]‖/‖v‖² over all q (f the TCP position), from
/// ‖∂²p/∂q_i∂q_j‖ ≤ ‖p − o_max(i,j)‖ ≤ Σ_{k ≥ max(i,j)} √(a_k² + d_k²) + ‖tool translation‖ and
/// Gershgorin on that 6×6 matrix, rounded upward.
double RemainderBoundUpper(const ur::UrModel& model);

/// J̄_rig: upper bound of ‖J_pos(q)‖₂ over all q, ‖J‖_F ≤ √(Σ_j L_j²) with the reach bounds of
/// RemainderBoundUpper, rounded upward.
double JacobianBoundUpper(const ur::UrModel& model);

/// The numbers (P2) and (P3) work with (all rigorous bounds, see Certify).
struct ErrorObligationData {
  double T = 0.0, s = 0.0, G_max = 0.0, sqrt_lambda_min_lower = 0.0, qd_min = 0.0;
  double c_f = 0.0, alpha = 0.0, b_floor = 0.0, margin_rel = 0.0, margin_abs = 0.0;
  double decrease_step = 0.0;    ///< the filter's cap δ (b's y − δ term; 0: none)
  double margin_actuator = 0.0;  ///< the filter's m_w + m_q (P0 checks it covers W and the grid)
  double c_excess_upper = 0.0;   ///< (c_rig − c_f)⁺, upper
  double U_box_sq_upper = 0.0;
  double y_rho = 0.0;           ///< lower bound of √λ_min ρ_b
  double localize_width = 0.0;  ///< a failing leaf wider than this is split (y_max / 1024)
};
/// (P2) with a given κ on y ∈ [y.lo, y.hi]: *U_upper and the upper bound of the obligation
/// (F(y)/y² for y.lo > 0, else F(y)); true when U ≤ qd_min (the bound is then meaningful).
bool FeasibilityUpper(const ErrorObligationData& d, const Interval& y, double kappa,
                      double* U_upper, double* upper);
/// (P2) then (P3) on one y leaf with the best κ: data = κ, U upper, (P2) upper, (P3) upper;
/// failed when no κ works at the midpoint of a leaf at most localize_width wide or D(y) − y ≥ 0
/// at an end point, else split.
BoxResult EvaluateErrorLeaf(const ErrorObligationData& d, const Interval& y);
/// Upper bound of D(y) − y at the point y.
double DecreaseUpper(const ErrorObligationData& d, double y);
/// The κ candidates tried on every leaf: 2^(−j/8), j = 0 … 240.
double KappaCandidate(int j);
inline constexpr int kKappaCandidates = 241;

}  // namespace lyapac::certify
