#pragma once
/// The certificate of the verified controller `ac-certified` as data (docs/design.md "The verified
/// controller"): what was proved, over which region, with which constants, for which filter,
/// and every leaf of the proof so that `lyapac certify --check` can replay it. Its JSON form is
/// `certificate.json`. Light layer: Eigen and nlohmann_json only (no interval library, no
/// solver), so the robot loop can load a certificate and refuse one made for another set-up.
/// Producing a certificate is certify/certify.h; re-checking it with MPFI is
/// certify/certify_check.h. Not in the paper.
///
/// What a holding certificate states: for every q in the certified region (InCertifiedRegion:
/// the union of the proved (P1) leaves, a sound inner approximation of {q in the joint box :
/// σ_min(J_pos(q)) ≥ s}), every reference step ‖G‖ ≤ G_max, every error with ρ_b ≤ ‖e‖ ≤ E and
/// ANY actor output û, the filter's command u gives, for the true plant (FK at q + T u),
/// V(e(k+1)) < V(e(k)), V = ½‖Lᵀe‖² (the filter's factor L of Q).

#include <array>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "controller/lyapunov_filter.h"
#include "controller/trajectory.h"
#include "ur/model.h"
#include "ur/types.h"

namespace lyapac::lyapunov {

/// A constant of the proof and how it was bounded.
struct CertifiedConstant {
  std::string name;  ///< e.g. "H_rig_m"
  double value = 0.0;
  std::string bound;  ///< "upper", "lower" or "exact" (which side of the true value it is)
  std::string how;    ///< one sentence: the method
};

/// Outcome of one leaf of the proof. (P1) leaves are proved (part of the region), excluded (the
/// box's midpoint has σ_min < s: the box meets the complement of {σ_min ≥ s}; not part of the
/// region) or undecided (budget, depth or the refinement rule stopped; not part of the region).
/// (P2), (P3) leaves are proved, failed (the obligation fails at a point) or undecided. With the
/// filter's singularity barrier (LyapunovFilterConstants::barrier) a (P1) leaf may instead be
/// below the barrier: h(q) < h_min is proved on its box (not part of the region, and no q with
/// h(q) ≥ h_min lies in it).
enum class LeafStatus { kProved, kFailed, kUndecided, kExcluded, kBelowBarrier };
/// 'p', 'f', 'u', 'x', 'b' (the one-character codes of certificate.json's status strings).
char ToChar(LeafStatus s);
/// Inverse of ToChar; throws std::invalid_argument on another character.
LeafStatus LeafStatusFromChar(char c);

/// The region `lyapac certify` is asked to prove the certified controller's one-step decrease
/// over (certify/certify.h): a joint box, where σ_min(J_pos(q)) ≥ s is proved, and an error
/// bound. The reference's speed bound comes from the run's reference.
struct RegionSpec {
  Vector6d q_min_rad = Vector6d::Constant(-2.0 * 3.14159265358979323846);  ///< joint box
  Vector6d q_max_rad = Vector6d::Constant(2.0 * 3.14159265358979323846);
  double sigma_min_m = 0.05;  ///< s [m/rad]: proved lower bound of σ_min(J_pos) on the box
  double error_max_m = 2.0;   ///< E [m]: the shell's outer radius
  /// Checks the box (lo < hi, inside the model's limits), s > 0 and E > 0, naming the field
  /// (certificate.joint_box_rad[i], certificate.sigma_min_m, certificate.error_max_m).
  bool IsValid(const ur::UrModel& model, std::string* why) const;
};

/// The region the certificate speaks about.
struct CertificateRegionData {
  Vector6d q_min_rad = Vector6d::Zero();  ///< joint box (joints 1 and 6 unused, see below)
  Vector6d q_max_rad = Vector6d::Zero();
  double sigma_min_m = 0.0;  ///< s: proved lower bound of σ_min(J_pos) over the box [m/rad]
  double error_max_m = 0.0;  ///< E: ‖e‖ ≤ E
  double G_max_m = 0.0;      ///< bound on ‖G(k)‖ = ‖x_d(k+1) − x_d(k)‖ [m]
  std::string G_max_how;     ///< how G_max was bounded (analytic for all t, or sampled)
  double reference_speed_bound_m_s = 0.0;   ///< bound on ‖ẋ_d‖ [m/s]
  double reference_accel_bound_m_s2 = 0.0;  ///< bound on ‖ẍ_d‖ [m/s²] (informative)
  std::string reference_type;               ///< "ellipse", "circle", "line" or "csv"
  controller::TrajectoryOptions reference;  ///< the reference G_max was bounded for
};

/// Counters of one branch and bound.
struct SearchCounts {
  long long explored = 0;       ///< boxes (or y intervals) evaluated
  long long proved = 0;         ///< leaves proved
  long long undecided = 0;      ///< leaves left when a budget ran out
  long long failed = 0;         ///< leaves where the obligation fails at a point
  long long excluded = 0;       ///< (P1) leaves whose midpoint has σ_min < s (not in the region)
  long long below_barrier = 0;  ///< (P1) leaves with h < h_min proved (barrier certificates)
  int max_depth_reached = 0;
};

/// The leaves of (P1), columnar: bisection path ('0' lower half, '1' upper half), status, and
/// the proved lower bound of σ_min over the leaf's box [m/rad] (or the midpoint's σ_min when
/// excluded).
struct JointLeaves {
  std::vector<std::string> path;
  std::string status;  ///< one ToChar code per leaf
  std::vector<double> sigma_lower_m;
};

/// The leaves of (P2) and (P3) over y = ‖Lᵀe‖ ∈ [0, y_max], columnar.
struct ErrorLeaves {
  std::vector<std::string> path;
  std::string status;           ///< (P2) and (P3) together
  std::vector<double> kappa;    ///< κ of the candidate u_c = J⁺(G + κe)/T
  std::vector<double> U_upper;  ///< upper bound of ‖u_c‖₂ [rad/s]
  /// Upper bound of the (P2) obligation over the leaf (< 0 proves it; F(y)/y² for y_lo > 0,
  /// F(y) for the leaf at 0; see certify/certify.h).
  std::vector<double> feasibility_upper;
  /// Upper bound of D(y) − y at the leaf's end points inside [y_ρ, y_max] (< 0 proves (P3));
  /// NaN (null in JSON) when the leaf lies below y_ρ.
  std::vector<double> decrease_upper;
};

/// The first failing leaf or constant.
struct CertificateFailure {
  bool present = false;
  std::string obligation;              ///< "P0", "P1", "P2", "P3" or "coverage"
  std::string path;                    ///< bisection path of the leaf ("" for P0)
  std::vector<double> box_lo, box_hi;  ///< the leaf's box (joints) or y interval
  std::string message;
  nlohmann::json numbers = nlohmann::json::object();  ///< the numbers that failed
};

/// Where a closed-loop run lies with respect to the certified region. Per step k, with q(k) in
/// the region (InCertifiedRegion): 'b' when ‖e(k)‖ < ρ_b (inside the ball, whose invariance
/// needs the filter's feasibility, proved on the region only), 'r' when ‖e(k)‖ ≤ E; '-'
/// otherwise (uncovered, q(k) outside the region included). The run enters at its first covered
/// step; it is covered when no step after that is uncovered (then it stays in the certified region
/// or the ball).
struct RunCoverage {
  std::string controller;  ///< e.g. "ac-certified"
  double t0_s = 0.0;       ///< time of step 0
  double sample_time_s = 0.0;
  std::string step_status;              ///< one code per step
  bool covered = false;                 ///< entered, and uncovered_steps_after = 0
  long long entry_step = -1;            ///< the first covered step (−1: none)
  double entry_s = 0.0;                 ///< its time (NaN: none)
  long long uncovered_steps_after = 0;  ///< uncovered steps after the entry
  long long covered_from_step = -1;     ///< first step from which all are covered (−1: none)
  double covered_from_s = 0.0;          ///< its time (NaN: none)
  long long steps_in_region = 0, steps_in_ball = 0, steps_uncovered = 0;
};

/// Derives the summary fields of r from r->step_status.
void SummarizeRunCoverage(RunCoverage* r);

/// The rate the certificate guarantees (issue 27, item 4). On every step with q in the region
/// and ρ_b ≤ ‖e‖ ≤ E the filter's constraint holds, so y = ‖Lᵀe‖ = √V obeys
/// y(k+1) ≤ √(1 − α) y(k) (controller/lyapunov_filter.h; b = √(1 − α) y above the ball's level).
/// With √λ_min ‖e‖ ≤ y ≤ √λ_max ‖e‖, a state with ‖e‖ = e0 has ‖e‖ ≤ target after at most
///   N = ⌈2 ln(√(λ_max/λ_min) e0 / target) / (−ln(1 − α))⌉ + 1 steps
/// (the + 1 absorbs the rounding of the logarithms; N = 0 when the ratio is ≤ 1), and stays
/// below it while the run stays in the region. For the scenario's start: t_cert = N T. It holds
/// when the certificate holds and the start is in the region, and a run inside it (the monitor
/// finds it in the region, the actuator inside W) reaches 1 cm by t_cert: a bound, not a
/// prediction. Behind a latency of d periods (the filter predicts d periods ahead) the decrease
/// starts at step d, from the measured e(d), ‖e(d)‖ ≤ ‖ê(d)‖ + J̄ √6 d W̄ (from_error_m): N + d
/// steps.
/// With the filter's decrease cap δ > 0, y(k+1) ≤ max(r y(k), y(k) − δ), r = √(1 − α): above
/// y* = δ/(1 − r) a step takes δ off y, below it the factor r applies. For any Ŷ ≥ y*,
/// N₁ = ⌈(y0 − Ŷ)/δ⌉⁺ steps bring y to at most Ŷ, and on y ≤ Ŷ, max(r y, y − δ) ≤ r′ y with
/// r′ = 1 − δ/Ŷ (≥ r: for y ≤ y* it is r y; above, y − δ = y(1 − δ/y) ≤ y(1 − δ/Ŷ)); then
/// N₂ = ⌈ln(Ŷ/y_t)/(−ln r′)⌉⁺ + 1 more reach y_t = √λ_min target: N = N₁ + N₂ (+ d).
struct CertifiedRate {
  bool computed = false;      ///< there is a recorded run (absent in older certificates)
  bool holds = false;         ///< computed, the certificate holds and the start is in the region
  std::string why_not;        ///< when computed but not holds
  double target_m = 0.01;     ///< the error level (1 cm, as time_to_1cm_s)
  double from_error_m = 0.0;  ///< ‖e(0)‖ at the scenario's start (‖e(d)‖'s bound) [m]
  long long steps = 0;        ///< N (+ d behind a latency)
  double t_cert_s = 0.0;      ///< N T
  /// The recorded run's own time from its start to ‖e‖ < target for good (NaN: never).
  double measured_s = 0.0;
};

/// N of CertifiedRate for the filter's constants, from ‖e‖ = e0 to target (> ρ_b), plus the
/// filter's latency_periods d.
long long CertifiedSteps(const controller::LyapunovFilterConstants& filter, double e0_m,
                         double target_m);

/// A trie over the (P1) leaf paths for an O(depth) lookup: node 0 the root, child[n] the lower
/// and upper child (−1: none), status[n] the leaf's code (0 for an inner node).
struct RegionIndex {
  std::vector<std::array<int, 2>> child;
  std::string status;
};

/// What a certificate rests on and what it leaves out, stated in the artefact the user keeps
/// (certificate.json `assumptions`, certificate.md): the plant and the actuator the decrease is
/// proved for, the obligations proved, and what is not proved.
struct CertificateAssumptions {
  std::string plant;                    ///< the plant model of the proof
  std::string actuator;                 ///< what the arm is assumed to do with a command
  std::vector<std::string> proved;      ///< the obligations, in words
  std::vector<std::string> not_proved;  ///< what the statement does not cover
};

/// The assumptions of a certificate for model and filter, as `certify` states them (a sampled
/// G_max, for a reference other than the ellipse, adds its caveat).
CertificateAssumptions AssumptionsOf(const ur::UrModel& model,
                                     const controller::LyapunovFilterConstants& filter,
                                     bool sampled_reference_bound);

/// How much of the joint box the certified region covers (issue 27, item 3), sampled, not
/// proved: `samples` q drawn uniformly from the joint box (seeded), `regular` of them with
/// σ_min(J_pos(q)) ≥ s in floating point, `proved_regular` of those inside the region
/// (InCertifiedRegion), `proved` of all. fraction = proved_regular / regular, with its 95 %
/// Wilson interval; a shard counts only its own subtrees.
struct RegionVolume {
  long long samples = 0;  ///< 0: not sampled
  std::uint64_t seed = 1;
  long long regular = 0;
  long long proved_regular = 0;
  long long proved = 0;
  double fraction = 0.0;  ///< of the box's regular volume in the region (NaN: none regular)
  double fraction_lo = 0.0, fraction_hi = 0.0;
};

/// A certificate (or one shard of it).
struct Certificate {
  bool holds = false;
  double radius_m = 0.0;  ///< ρ_b: V decreases strictly wherever ρ_b ≤ ‖e‖ ≤ E
  std::string statement;  ///< what is proved, in words
  ur::UrModel model;      ///< DH, tool, frame, speed limits it was made for
  controller::LyapunovFilterConstants filter;  ///< the filter's constants it was made for
  CertificateRegionData region;
  std::vector<CertifiedConstant> constants;
  // The (P1) branch and bound.
  std::vector<int> branched_joints;  ///< 0-based joint indices bisected (1…4, and 5 off-axis)
  std::vector<int> fixed_joints;     ///< joints held at fixed_values_rad (σ_min invariant)
  std::vector<double> fixed_values_rad;
  int split_depth = 0;  ///< levels split before the subtrees are distributed
  int max_depth = 0;
  /// Refinement rule: an undecided box deeper than this is bisected only when it holds a run
  /// state with ‖e‖ ≥ ρ_b (−1: every undecided box is bisected up to max_depth).
  int base_depth = -1;
  long long seeds = 0;           ///< run states used as seeds (inside the root box)
  double seed_margin_rad = 0.0;  ///< the seeds q ± m e_j around each (CertifyOptions)
  long long max_boxes = 0;
  SearchCounts joint_counts;
  JointLeaves joint_leaves;
  // The (P2), (P3) search over y.
  double y_max = 0.0;  ///< upper end of y: √λ_max E rounded up
  double y_rho = 0.0;  ///< lower bound of √λ_min ρ_b: (P3) is proved for y ≥ y_rho
  int y_max_depth = 0;
  SearchCounts error_counts;
  ErrorLeaves error_leaves;
  bool filter_covers_remainder = false;  ///< c_f ≥ c_rig: (P3) reduces to β < y
  bool invariant_ball_proved = false;    ///< V(k+1) ≤ max((1 − α)V, ½ b_f²) everywhere
  /// With the filter's barrier: every (P1) leaf is proved or below the barrier, so every q of the
  /// joint box with h(q) ≥ h_min lies in the region (derived by ConcludeCertificate; the holding
  /// certificate needs it). False without the barrier.
  bool barrier_region_complete = false;
  CertificateFailure first_failure;
  std::vector<RunCoverage> runs;  ///< the scenario's runs against the region (reported, not proved)
  CertifiedRate rate;             ///< t_cert from the scenario's start (the first run's)
  RegionVolume volume;            ///< the region's share of the box (sampled; ConcludeCertificate)
  bool runs_covered = false;      ///< every run is covered (false when there is none)
  std::vector<std::string> notes;
  CertificateAssumptions assumptions;  ///< absent (empty) in certificates made before it
  int shard_index = 0, shard_count = 1;
  std::vector<int> subtrees;  ///< the (P1) subtrees this certificate covers, ascending
  double wall_time_s = 0.0;
  std::string git_revision;
  /// Built from joint_leaves by BuildRegionIndex (CertificateFromJson and ConcludeCertificate
  /// call it); not serialised. Stale or empty: InCertifiedRegion scans the leaves instead.
  RegionIndex region_index;

  /// The value of the constant called name; throws std::invalid_argument if there is none.
  double constant(std::string_view name) const;
};

/// (Re)builds c->region_index from c->joint_leaves (left empty when the paths are not a
/// prefix-free 0/1 set).
void BuildRegionIndex(Certificate* c);

/// Membership of the certified region, allocation-free: q's joints lie in the joint box (all six,
/// though the proof does not depend on the fixed joints 1 and 6) and the (P1) leaf containing q —
/// found by descending the bisection from the root box (lyapunov/bisection.h) — is proved.
/// O(depth) with the index, O(leaves · depth) without it.
bool InCertifiedRegion(const Certificate& c, const Vector6d& q);

/// Where a state lies with respect to a certificate's region (CertifiedRegion::Check).
enum class RegionStatus {
  kInside,         ///< in a proved (P1) leaf, ‖e‖ ≤ E and ‖G‖ ≤ G_max
  kJointBox,       ///< a branched joint outside the certificate's joint box
  kUnprovedLeaf,   ///< in the joint box, but in a leaf where σ_min ≥ s is not proved
  kBelowBarrier,   ///< in a leaf where h < h_min is proved (a barrier certificate's 'b' leaf)
  kErrorMax,       ///< ‖e‖ > E
  kReferenceStep,  ///< ‖G‖ > G_max
};
/// "inside", "joint_box", "unproved_leaf", "below_barrier", "error_max", "reference_step".
std::string_view ToString(RegionStatus s);

/// The region a certificate speaks about, as its (P1) bisection tree, for a membership test once
/// per control cycle: q is in the region iff its branched joints lie in the joint box and the
/// leaf reached by descending the recorded bisections (certify/branch_and_bound.h: the widest
/// branched dimension, ties the lowest index, halves at the midpoint; a coordinate on a midpoint
/// goes to the lower half) is proved. Joints the proof holds fixed (σ_min does not depend on
/// them) are not checked. Not in the paper.
class CertifiedRegion {
 public:
  /// Builds the tree from c's joint leaves. Throws std::invalid_argument naming the field when a
  /// path has a character other than '0'/'1', the paths are not prefix-free, or the status
  /// string does not match the paths. Does not check c.holds (CheckCompatible does).
  explicit CertifiedRegion(const Certificate& c);

  /// Where (q, ‖e‖, ‖G‖) lies; the first failing condition in the order of RegionStatus.
  /// Allocation-free, O(depth of the tree). A non-finite G_max (not bounded) is not checked.
  RegionStatus Check(const Vector6d& q, double error_norm_m, double reference_step_m) const;
  /// The joints' part of Check: kInside, kJointBox or kUnprovedLeaf.
  RegionStatus CheckJoints(const Vector6d& q) const;

  int num_leaves() const { return num_leaves_; }
  int num_proved_leaves() const { return num_proved_; }
  double error_max_m() const { return error_max_m_; }
  double G_max_m() const { return G_max_m_; }

 private:
  struct Node {
    std::int32_t child[2] = {-1, -1};  // lower, upper half; −1: none
    char status = 0;                   // a leaf's ToChar code, 0 for an inner node
  };
  std::vector<Node> nodes_;  // nodes_[0] is the root
  std::vector<int> branched_;
  Vector6d lo_ = Vector6d::Zero(), hi_ = Vector6d::Zero();
  double error_max_m_ = 0.0;
  double G_max_m_ = 0.0;
  int num_leaves_ = 0;
  int num_proved_ = 0;
};

nlohmann::json ToJson(const Certificate& c);
/// Inverse of ToJson; throws std::invalid_argument naming a missing or malformed field.
Certificate CertificateFromJson(const nlohmann::json& j);

/// Throws std::invalid_argument naming the first field of the certificate that differs from
/// the set-up (model type, frame, DH table, tool, T, Q, speed limits, then every filter
/// constant: "certificate field 'filter.c': certificate has X, controller has Y"). Doubles are
/// compared exactly: the same inputs give the same constants. Also throws if !c.holds or c is
/// one shard of a certificate.
void CheckCompatible(const Certificate& c, const ur::UrModel& model, double sample_time_s,
                     const Matrix3d& Q, const Vector6d& qd_max_rad_s,
                     const controller::LyapunovFilterConstants& filter);

}  // namespace lyapac::lyapunov
