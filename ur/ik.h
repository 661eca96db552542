#pragma once
/// Closed-form inverse kinematics of the UR family (issue 28): the eight analytic branches of the
/// UR geometry (standard DH, a2, a3, d1, d4, d5, d6 non-zero, α = π/2, 0, 0, π/2, −π/2, 0; the
/// derivation follows Hawkins, "Analytic Inverse Kinematics for the Universal Robots UR-5/UR-10
/// Arms", 2013, redone from the DH table in ik.cc) for a TCP pose in the model's reporting frame.
/// Allocation-free; a calibrated model refines each branch by Newton steps on its own FK.
///
/// Angles: every returned q_i is wrapped into (−π, π]; ShiftToSeed / NearestEquivalent move a
/// solution to the 2π-equivalent nearest a seed within the joint limits (±2π on every UR arm).
/// Branches are defined on the DH angles θ_i = q_i + theta_offset_i (θ = q on nominal models):
///   shoulder = +1 when θ1 = φ + π/2 + acos(d4 / r) (φ, r: azimuth and horizontal distance of
///              the wrist centre, the origin of DH frame 5), −1 for φ + π/2 − acos(d4 / r);
///              equivalently shoulder = +1 when a2 cos θ2 + a3 cos θ23 + d5 sin θ234 ≤ 0;
///   wrist    = +1 when sin θ5 ≥ 0 (−1: the flipped wrist);
///   elbow    = +1 when sin θ3 ≥ 0.

#include <Eigen/Core>
#include <array>
#include <limits>
#include <string>
#include <string_view>

#include "common/enum_names.h"
#include "ur/model.h"
#include "ur/types.h"

namespace lyapac::ur {

/// The number of analytic branches (shoulder × wrist × elbow).
inline constexpr int kNumIkBranches = 8;

/// One analytic branch: each sign is +1 or −1 (definitions in the file comment).
struct IkBranch {
  int shoulder = 1;
  int wrist = 1;
  int elbow = 1;
  friend bool operator==(const IkBranch&, const IkBranch&) = default;
};

/// The branch's index 0..7 in IkSolutions: 4·(shoulder < 0) + 2·(wrist < 0) + (elbow < 0).
int BranchIndex(const IkBranch& branch);
/// The branch at index 0..7 (debug-asserted).
IkBranch BranchFromIndex(int index);
/// "shoulder+ wrist- elbow+" and so on. Allocation-free.
std::string_view ToString(const IkBranch& branch);
/// Parses a name of ToString(IkBranch); throws std::invalid_argument listing the valid names.
IkBranch IkBranchFromString(std::string_view name);

/// The branch the joint angles q [rad] (6) belong to, from the model's DH table (the nominal one
/// of a calibrated model). Labels configurations for other code; on a branch boundary (sin θ5 = 0,
/// sin θ3 = 0 or the shoulder singularity) the sign is +1.
IkBranch BranchOf(const UrModel& model, const Eigen::Ref<const Vector6d>& q);

/// Why a branch is missing, or which singularity a returned branch sits on.
///  kNone: a regular solution.
///  kWristSingular (valid): |sin θ5| ≤ wrist_singular_tolerance; joint 6's axis is parallel to
///    those of joints 2 to 4 and the pose fixes a one-parameter family: q6 is set to
///    IkOptions::wrist_singular_q6_rad and q2, q3, q4 follow.
///  kShoulderSingular (valid): the wrist centre, moved into the arm plane, lies on the base axis
///    (sin acos(d4 / r) ≤ fold_singular_tolerance): both shoulder branches coincide.
///  kElbowSingular (valid): |sin θ3| ≤ fold_singular_tolerance (arm stretched or folded): both
///    elbow branches coincide.
///  kShoulderUnreachable: the wrist centre lies inside the cylinder r < |d4| about the base axis
///    (|d4 / r| > 1 + reach_tolerance); every branch.
///  kElbowUnreachable: the elbow's cosine |cos θ3| > 1 + reach_tolerance (target too far or too
///    close); both elbow branches of a shoulder and wrist.
///  kNotConverged: calibrated model, the Newton refinement did not reach refine_tolerance.
///  kDuplicate: calibrated model, the refinement converged onto another branch's solution (near a
///    nominal fold the seed lay on the other side).
///  kOutsideJointLimits: ShiftToSeed found no 2π-equivalent of some joint within its limits.
/// A valid branch carries the first singular value in the order wrist, shoulder, elbow.
enum class IkFailure {
  kNone,
  kWristSingular,
  kShoulderSingular,
  kElbowSingular,
  kShoulderUnreachable,
  kElbowUnreachable,
  kNotConverged,
  kDuplicate,
  kOutsideJointLimits,
};
/// The names of IkFailure values (common/enum_names.h).
inline constexpr common::EnumName<IkFailure> kIkFailureNames[] = {
    {IkFailure::kNone, "none"},
    {IkFailure::kWristSingular, "wrist_singular"},
    {IkFailure::kShoulderSingular, "shoulder_singular"},
    {IkFailure::kElbowSingular, "elbow_singular"},
    {IkFailure::kShoulderUnreachable, "shoulder_unreachable"},
    {IkFailure::kElbowUnreachable, "elbow_unreachable"},
    {IkFailure::kNotConverged, "not_converged"},
    {IkFailure::kDuplicate, "duplicate"},
    {IkFailure::kOutsideJointLimits, "outside_joint_limits"},
};
std::string_view ToString(IkFailure failure);
/// Parses a name of kIkFailureNames; throws std::invalid_argument otherwise.
IkFailure IkFailureFromString(std::string_view name);
/// True for the three singular values, which accompany a valid solution.
bool IsSingular(IkFailure failure);

/// Options of SolveIk.
struct IkOptions {
  /// q6 [rad] returned on a wrist-singular branch, where the pose does not fix it (NearestBranch
  /// sets it to the seed's q6). Wrapped into (−π, π].
  double wrist_singular_q6_rad = 0.0;
  /// |sin θ5| at or below which a branch is wrist-singular. Below 1e-12 the q6 the pose gives is
  /// uncertain by more than ~1e-4 rad (round-off ~1e-16 divided by |sin θ5|), and replacing it
  /// with wrist_singular_q6_rad (q2, q3, q4 following) changes the flange pose by O(|sin θ5|),
  /// ~1e-12 rad (and m per m beyond the wrist).
  double wrist_singular_tolerance = 1e-12;
  /// Sine (dimensionless) at or below which the two shoulder or the two elbow branches are
  /// reported as coincident (kShoulderSingular, kElbowSingular): the sines come from
  /// sqrt(1 − cos²) with cos rounded to ~4e-16, so below ~3e-8 they cannot be told from 0;
  /// 1e-7 adds a factor of three.
  double fold_singular_tolerance = 1e-7;
  /// How far beyond 1 a shoulder or elbow cosine (dimensionless) may be and still be clamped
  /// onto the boundary of the workspace: a pose computed on the boundary carries cosines rounded
  /// by ~1e-15; beyond 1 + this the target is unreachable.
  double reach_tolerance = 1e-12;
  /// Newton steps per branch on a calibrated model (or a DH table off the UR structure) after the
  /// path tracking (SolveIk): quadratic convergence from the tracked point takes 2 to 4; 20
  /// leaves room for branches near a fold, where it is linear.
  int max_refine_iterations = 20;
  /// Refinement target: ‖p − p*‖ [m] and ‖R − R*‖_F (dimensionless) both at most this. FK
  /// round-off is ~1e-15 at the UR's metre scale, so 1e-12 is reached without stalling.
  double refine_tolerance = 1e-12;

  /// Checks every field (finite, tolerances in [0, 1), iterations in [0, 1000], refine_tolerance
  /// > 0); on failure writes "IkOptions.<field>: expected ..., got ..." to *why and returns false.
  bool IsValid(std::string* why) const;
};

/// The eight branches of one pose, indexed by BranchIndex. q of an invalid branch is NaN.
struct IkSolutions {
  std::array<Vector6d, kNumIkBranches> q;  ///< joint angles [rad], each in (−π, π]
  std::array<bool, kNumIkBranches> valid{};
  std::array<IkFailure, kNumIkBranches> why{};
  /// Newton steps taken per branch, tracking included (0 on the closed form of a nominal model).
  std::array<int, kNumIkBranches> refine_iterations{};
  /// Valid branches (coincident branches at a singularity count separately).
  int count = 0;
};

/// True when `model` has no calibration and its DH table has the UR structure exactly (a1 = a4 =
/// a5 = a6 = 0, d2 = d3 = 0, α within 1e-15 of π/2, 0, 0, π/2, −π/2, 0; any θ offsets and any
/// d1, a2, a3, d4, d5, d6): SolveIk then returns the closed form as it is. Otherwise (a
/// ur_description calibration, or DH deltas with δα, δa1 ... from ApplyDhDeltas) the closed form
/// of the structural part of the table (d1, a2, a3, d4, d5, d6, θ offsets; the nominal table of
/// a calibrated model) seeds Newton steps on the model's own FK.
bool HasClosedFormGeometry(const UrModel& model);

/// The eight branches reaching the TCP pose T_base_tcp (4×4, in the model's reporting frame B,
/// the model's tool included): the base and tool transforms are removed and the closed form
/// solves the flange pose.
/// On a model without HasClosedFormGeometry (a calibrated one) each branch is refined instead of
/// refused: the closed form of the nominal geometry (cosines clamped up to 0.25 beyond reach,
/// sines kept ≥ 0.1 from a fold) is the seed, which the calibrated FK maps to a pose millimetres
/// from the target; Newton steps on that FK (6×6 geometric Jacobian of ComputeKinematics, damped
/// by 1e-12) track the straight path from there to the target in 2 mm / 2 mrad steps, then
/// converge until the TCP pose is within refine_tolerance (1e-12); failing that the branch is
/// kNotConverged (or unreachable, for a seed from beyond reach), and a branch that lands on an
/// earlier branch's solution is kDuplicate. A refined branch keeps the singular flag of its
/// nominal seed. Within about the calibration's size of a nominal fold a branch can be lost this
/// way (measured on 2 mm / 2 mrad calibrations: 0.3 % of random configurations not recovered,
/// each within sine 0.3 of a fold); every branch returned reproduces the pose to 1e-12.
/// Allocation-free. Throws std::invalid_argument naming the field for a non-finite entry of
/// T_base_tcp, a rotation block not orthonormal (‖RᵀR − I‖_F > 1e-9 or det < 0), a last row
/// other than (0, 0, 0, 1), invalid options, or a model whose a2 or a3 is zero or not finite.
IkSolutions SolveIk(const UrModel& model, const Eigen::Ref<const Matrix4d>& T_base_tcp,
                    const IkOptions& options = {});

/// Writes to *q_out the joint angles equivalent to q [rad] (6) modulo 2π, each the one nearest
/// q_seed_i within [q_min_i, q_max_i]. Returns false when some joint has no equivalent within
/// its limits (that joint of *q_out is then the equivalent nearest the seed).
bool NearestEquivalent(const UrModel& model, const Eigen::Ref<const Vector6d>& q,
                       const Eigen::Ref<const Vector6d>& q_seed, Vector6d* q_out);

/// Moves every valid branch of *solutions to NearestEquivalent of q_seed; a branch without an
/// equivalent within the limits becomes invalid (kOutsideJointLimits) and count drops.
void ShiftToSeed(const UrModel& model, const Eigen::Ref<const Vector6d>& q_seed,
                 IkSolutions* solutions);

/// The branch solution nearest a seed.
struct IkNearest {
  bool valid = false;
  int index = -1;  ///< BranchIndex of the branch, −1 when none is valid
  IkBranch branch;
  /// Joint angles [rad], the 2π-equivalent nearest the seed within the limits; NaN when invalid.
  Vector6d q = Vector6d::Constant(std::numeric_limits<double>::quiet_NaN());
  /// The branch's singular flag, or (none valid) the failure of branch 0.
  IkFailure why = IkFailure::kNone;
  double distance_rad = std::numeric_limits<double>::infinity();  ///< ‖q − q_seed‖₂
};

/// SolveIk with wrist_singular_q6_rad = q_seed[5], ShiftToSeed, then the valid branch with the
/// smallest ‖q − q_seed‖₂. Allocation-free; throws as SolveIk.
IkNearest NearestBranch(const UrModel& model, const Eigen::Ref<const Matrix4d>& T_base_tcp,
                        const Eigen::Ref<const Vector6d>& q_seed, const IkOptions& options = {});

}  // namespace lyapac::ur
