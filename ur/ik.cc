#include "ur/ik.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>

#include "ur/kinematics.h"

namespace lyapac::ur {

namespace {
constexpr double kPi = std::numbers::pi;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Names by BranchIndex.
constexpr std::array<std::string_view, kNumIkBranches> kBranchNames{
    "shoulder+ wrist+ elbow+", "shoulder+ wrist+ elbow-", "shoulder+ wrist- elbow+",
    "shoulder+ wrist- elbow-", "shoulder- wrist+ elbow+", "shoulder- wrist+ elbow-",
    "shoulder- wrist- elbow+", "shoulder- wrist- elbow-"};

// x wrapped into (−π, π] (std::remainder only when needed: it is slow).
double WrapToPi(double x) {
  if (x > -kPi && x <= kPi) return x;
  double y = std::remainder(x, 2.0 * kPi);
  if (y <= -kPi) y += 2.0 * kPi;
  return y;
}

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.6g", v);
  return buf;
}

// The lengths of the closed form: the structural part of the DH table (UR frames 1..6).
struct Geometry {
  double d1, a2, a3, d4, d5, d6;
  std::array<double, kNumJoints> offset;  // θ_i = q_i + offset_i
};

Geometry GeometryOf(const UrModel& model) {
  Geometry g{};
  g.d1 = model.dh[0].d_m;
  g.a2 = model.dh[1].a_m;
  g.a3 = model.dh[2].a_m;
  g.d4 = model.dh[3].d_m;
  g.d5 = model.dh[4].d_m;
  g.d6 = model.dh[5].d_m;
  for (int i = 0; i < kNumJoints; ++i) g.offset[i] = model.dh[i].theta_offset_rad;
  return g;
}

void RequireArmLengths(const UrModel& model) {
  for (int i : {1, 2}) {
    const double a = model.dh[i].a_m;
    if (!(std::isfinite(a) && a != 0.0)) {
      throw std::invalid_argument("robot.dh[" + std::to_string(i) +
                                  "].a_m: expected a finite non-zero length for the closed-form "
                                  "inverse kinematics, got " +
                                  Num(a));
    }
  }
}

// Throws naming the entry when T is not a finite rigid transform.
void RequirePose(const Eigen::Ref<const Matrix4d>& T) {
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) {
      if (!std::isfinite(T(r, c))) {
        throw std::invalid_argument("T_base_tcp(" + std::to_string(r) + "," + std::to_string(c) +
                                    "): expected a finite value, got " + Num(T(r, c)));
      }
    }
  }
  if (T(3, 0) != 0.0 || T(3, 1) != 0.0 || T(3, 2) != 0.0 || T(3, 3) != 1.0) {
    throw std::invalid_argument("T_base_tcp row 3: expected (0, 0, 0, 1), got (" + Num(T(3, 0)) +
                                ", " + Num(T(3, 1)) + ", " + Num(T(3, 2)) + ", " + Num(T(3, 3)) +
                                ")");
  }
  const Matrix3d R = T.topLeftCorner<3, 3>();
  const double dev = (R.transpose() * R - Matrix3d::Identity()).norm();
  if (!(dev <= 1e-9)) {
    throw std::invalid_argument(
        "T_base_tcp rotation: expected an orthonormal 3x3 block (|R^T R - I|_F <= 1e-9), got "
        "|R^T R - I|_F = " +
        Num(dev));
  }
  if (!(R.determinant() > 0.0)) {
    throw std::invalid_argument(
        "T_base_tcp rotation: expected a rotation (det +1), got a reflection (det " +
        Num(R.determinant()) + ")");
  }
}

// The inverse of a rigid transform.
Matrix4d RigidInverse(const Eigen::Ref<const Matrix4d>& T) {
  Matrix4d inv = Matrix4d::Identity();
  inv.topLeftCorner<3, 3>() = T.topLeftCorner<3, 3>().transpose();
  inv.topRightCorner<3, 1>().noalias() = -inv.topLeftCorner<3, 3>() * T.topRightCorner<3, 1>();
  return inv;
}

// How the closed form treats the workspace boundary. Nominal: a cosine beyond 1 + reach_tolerance
// is unreachable, the rest is solved as it is. As the seed of a refinement (calibrated model):
// the calibrated arm reaches up to kMaxCalibrationDeviationM (2 cm) beyond the nominal boundary,
// a cosine change of up to ~0.18 on the UR3 (the smallest arm: L·δL / (a2 a3) for the elbow,
// δr / d4 for the shoulder), so cosines up to 1 + kSeedReachMargin are clamped and seeded; and
// every sine is kept at least kSeedMinSine from 0 so the seed's Jacobian is regular (a seed on a
// fold has J singular along the very direction the target lies in). kSeedMinSine and the tracking
// step below were chosen by measurement: every arm with a 2 mm / 2 mrad calibration of each joint
// origin, 2000 random q each; the sampled q was recovered in 99.7 % of the 18 000 samples (62
// missed; kSeedMinSine 0.02, 0.05, 0.1, 0.2 tried, 0.1 best), every miss within sine 0.3 of a
// nominal fold, where a millimetre calibration moves the fold itself.
struct Seeding {
  double reach_margin;
  double min_sine;
};
constexpr double kSeedReachMargin = 0.25;
constexpr double kSeedMinSine = 0.1;

// The DH angles θ of one branch and its singular flag (or failure).
struct BranchAngles {
  std::array<double, kNumJoints> theta{};
  IkFailure why = IkFailure::kNone;
  bool beyond_reach = false;  // a seed clamped from beyond 1 + reach_tolerance
};

// Step 1 (shoulder): the wrist centre p5 = p6 − d6 z6 satisfies p5 · z1 = d4 with
// z1 = (sin θ1, −cos θ1, 0), so r sin(θ1 − φ) = d4 and θ1 = φ + π/2 ± acos(d4 / r).
struct ShoulderSolution {
  std::array<double, 2> theta1{};  // by shoulder sign +1, −1
  bool reachable = true;
  bool singular = false;
  bool beyond_reach = false;  // a seed clamped from beyond 1 + reach_tolerance
};

ShoulderSolution SolveShoulder(const Vector3d& p5, double d4, const IkOptions& o,
                               const Seeding& seeding) {
  ShoulderSolution s;
  const double r = std::hypot(p5.x(), p5.y());
  if (std::abs(d4) > r * (1.0 + seeding.reach_margin)) {
    s.reachable = false;
    return s;
  }
  s.beyond_reach = std::abs(d4) > r * (1.0 + o.reach_tolerance);
  const double phi = std::atan2(p5.y(), p5.x());
  // ρ: the distance from the base axis of the wrist centre moved into the arm plane.
  const double rho = std::sqrt(std::max(0.0, (r - d4) * (r + d4)));
  // acos(d4 / r), without acos' loss near ±1.
  const double alpha = std::atan2(std::max(rho, seeding.min_sine * r), d4);
  s.singular = !(rho > o.fold_singular_tolerance * r);
  s.theta1 = {phi + kPi / 2 + alpha, phi + kPi / 2 - alpha};
  return s;
}

// Step 4 (elbow): the planar two-link problem X = a2 c2 + a3 c23, Y = a2 s2 + a3 s23 for both
// elbow signs; writes θ2, θ3 (theta[1], theta[2]), the elbow flag and whether the seed was
// clamped from beyond reach.
void SolveElbow(const Geometry& g, double X, double Y, const IkOptions& o, const Seeding& seeding,
                BranchAngles* elbow_plus, BranchAngles* elbow_minus) {
  const double c3 = (X * X + Y * Y - g.a2 * g.a2 - g.a3 * g.a3) / (2.0 * g.a2 * g.a3);
  if (std::abs(c3) > 1.0 + seeding.reach_margin) {
    elbow_plus->why = elbow_minus->why = IkFailure::kElbowUnreachable;
    return;
  }
  const double c3c = std::clamp(c3, -1.0, 1.0);
  const double s3_abs = std::sqrt(std::max(0.0, (1.0 - c3c) * (1.0 + c3c)));
  const double s3_seed = std::max(s3_abs, seeding.min_sine);
  const double theta3_plus = std::atan2(s3_seed, c3c);  // the elbow− branch is its negative
  for (int e = 0; e < 2; ++e) {
    BranchAngles& b = e == 0 ? *elbow_plus : *elbow_minus;
    b.beyond_reach = std::abs(c3) > 1.0 + o.reach_tolerance;
    const double s3 = e == 0 ? s3_seed : -s3_seed;
    // θ2 = atan2(Y, X) − atan2(a3 s3, a2 + a3 c3), as one atan2 of the rotated vector.
    const double u = g.a2 + g.a3 * c3c, v = g.a3 * s3;
    b.theta[1] = std::atan2(Y * u - X * v, X * u + Y * v);
    b.theta[2] = e == 0 ? theta3_plus : -theta3_plus;
    if (!(s3_abs > o.fold_singular_tolerance)) b.why = IkFailure::kElbowSingular;
  }
}

// Steps 2–3 for one shoulder and wrist sign: θ5 and θ6 from the rotation in frame 1,
// R16 = Rz(θ234) Ry(−θ5) Rz(θ6) (ZYZ), then θ234; then SolveElbow and θ4 = θ234 − θ2 − θ3.
// Writes both elbow branches.
void SolveWristAndArm(const Geometry& g, const Matrix3d& R06, const Vector3d& p5, double theta1,
                      int wrist, const IkOptions& o, const Seeding& seeding,
                      BranchAngles* elbow_plus, BranchAngles* elbow_minus) {
  const double c1 = std::cos(theta1);
  const double s1 = std::sin(theta1);
  // M = R01ᵀ R06 with R01 = Rz(θ1) Rx(π/2): rows x1ᵀ, y1ᵀ = (0, 0, 1), z1ᵀ applied to R06.
  Matrix3d M;
  M.row(0) = c1 * R06.row(0) + s1 * R06.row(1);
  M.row(1) = R06.row(2);
  M.row(2) = s1 * R06.row(0) - c1 * R06.row(1);
  // M = [[·, ·, −c234 s5], [·, ·, −s234 s5], [s5 c6, −s5 s6, c5]]. Cosines and sines are taken
  // from the normalised entries rather than cos(atan2(...)): the same values, fewer calls.
  const double s5_abs = std::hypot(M(0, 2), M(1, 2));
  const bool wrist_singular = !(s5_abs > o.wrist_singular_tolerance);
  const double s5_seed = wrist * std::max(s5_abs, seeding.min_sine);
  const double theta5 = std::atan2(s5_seed, M(2, 2));
  const double n5 = std::hypot(s5_seed, M(2, 2));
  const double c5 = M(2, 2) / n5, s5 = s5_seed / n5;
  double theta6, c6, s6;
  if (wrist_singular) {
    theta6 = WrapToPi(o.wrist_singular_q6_rad) + g.offset[5];
    c6 = std::cos(theta6);
    s6 = std::sin(theta6);
  } else {
    theta6 = std::atan2(-wrist * M(2, 1), wrist * M(2, 0));
    const double n6 = std::hypot(M(2, 0), M(2, 1));
    c6 = wrist * M(2, 0) / n6;
    s6 = -wrist * M(2, 1) / n6;
  }
  // Rz(θ234) = M Rz(−θ6) Ry(θ5): its first column is M (c6 c5, −s6 c5, −s5). Computing θ234
  // after θ6 keeps the pair consistent where θ6 is poorly determined (or chosen).
  const Vector3d col0 = M * Vector3d(c6 * c5, -s6 * c5, -s5);
  const double theta234 = std::atan2(col0.y(), col0.x());
  const double n234 = std::hypot(col0.x(), col0.y());
  const double c234 = col0.x() / n234, s234 = col0.y() / n234;
  // Frame 4's origin in frame 1 coordinates, less d4 z1: (a2 c2 + a3 c23, a2 s2 + a3 s23), from
  // p4 = p5 − d5 z4 with z4 = R01 (s234, −c234, 0).
  const double X = c1 * p5.x() + s1 * p5.y() - g.d5 * s234;
  const double Y = p5.z() - g.d1 + g.d5 * c234;
  SolveElbow(g, X, Y, o, seeding, elbow_plus, elbow_minus);
  for (BranchAngles* b : {elbow_plus, elbow_minus}) {
    if (b->why == IkFailure::kElbowUnreachable) continue;
    b->theta[0] = theta1;
    b->theta[3] = theta234 - b->theta[1] - b->theta[2];
    b->theta[4] = theta5;
    b->theta[5] = theta6;
    if (wrist_singular) b->why = IkFailure::kWristSingular;
  }
}

// The closed form for the flange pose T06 in the DH base frame. *beyond names, per branch, the
// boundary a refinement seed was clamped onto from beyond reach (kShoulderUnreachable,
// kElbowUnreachable), else kNone.
void ClosedForm(const Geometry& g, const Matrix4d& T06, const IkOptions& o, const Seeding& seeding,
                IkSolutions* out, std::array<IkFailure, kNumIkBranches>* beyond) {
  IkSolutions& sol = *out;
  const Matrix3d R06 = T06.topLeftCorner<3, 3>();
  const Vector3d p5 = T06.topRightCorner<3, 1>() - g.d6 * R06.col(2);
  const ShoulderSolution shoulder = SolveShoulder(p5, g.d4, o, seeding);
  for (int k = 0; k < kNumIkBranches; ++k) {
    sol.q[k].setConstant(kNaN);
    sol.valid[k] = false;
    sol.why[k] = IkFailure::kShoulderUnreachable;
    sol.refine_iterations[k] = 0;
    (*beyond)[k] = IkFailure::kNone;
  }
  sol.count = 0;
  if (!shoulder.reachable) return;
  for (int si = 0; si < 2; ++si) {
    for (int wi = 0; wi < 2; ++wi) {
      BranchAngles plus, minus;
      SolveWristAndArm(g, R06, p5, shoulder.theta1[si], wi == 0 ? 1 : -1, o, seeding, &plus,
                       &minus);
      for (int ei = 0; ei < 2; ++ei) {
        const BranchAngles& b = ei == 0 ? plus : minus;
        const int k = 4 * si + 2 * wi + ei;
        sol.why[k] = b.why;
        if (b.why == IkFailure::kElbowUnreachable) continue;
        // The singular flag in the order wrist, shoulder, elbow.
        if (b.why != IkFailure::kWristSingular && shoulder.singular) {
          sol.why[k] = IkFailure::kShoulderSingular;
        }
        if (shoulder.beyond_reach) {
          (*beyond)[k] = IkFailure::kShoulderUnreachable;
        } else if (b.beyond_reach) {
          (*beyond)[k] = IkFailure::kElbowUnreachable;
        }
        for (int i = 0; i < kNumJoints; ++i) sol.q[k][i] = WrapToPi(b.theta[i] - g.offset[i]);
        sol.valid[k] = true;
        ++sol.count;
      }
    }
  }
}

// Damping of the refinement's normal equations (JᵀJ + μ I) dq = Jᵀ e [rad², m²]: bounds the step
// where J is singular (a wrist-singular branch) and changes a regular step by a factor of at most
// μ / σ_min² (< 1e-6 for σ_min > 1e-3), which the next step removes.
constexpr double kRefineDamping = 1e-12;

// One Newton step on the model's own FK from *q towards the TCP pose (R_t, p_t); returns the
// errors ‖p − p_t‖ [m] and ‖R − R_t‖_F at *q before the step (taken only when `step`).
struct PoseErrors {
  double position;
  double rotation;
};
PoseErrors NewtonStep(const UrModel& model, const Matrix3d& R_t, const Vector3d& p_t, bool step,
                      Ur10Data* data, Vector6d* q) {
  ComputeKinematics(model, *q, data);
  const Vector3d e_p = p_t - data->p_BE;
  const PoseErrors err{e_p.norm(), (R_t - data->R_BE).norm()};
  if (!step) return err;
  // Orientation error as the vee of the skew part of R_t R_BEᵀ (sin(angle) · axis, in B).
  const Matrix3d Re = R_t * data->R_BE.transpose();
  Vector6d e;
  e << e_p, 0.5 * (Re(2, 1) - Re(1, 2)), 0.5 * (Re(0, 2) - Re(2, 0)), 0.5 * (Re(1, 0) - Re(0, 1));
  Matrix6d A;
  A.noalias() = data->J_geometric.transpose() * data->J_geometric;
  A.diagonal().array() += kRefineDamping;
  Vector6d rhs;
  rhs.noalias() = data->J_geometric.transpose() * e;
  const Eigen::LDLT<Matrix6d> ldlt(A);
  *q += ldlt.solve(rhs);
  return err;
}

// Path tracking of the refinement: the seed q0 solves the calibrated FK exactly for its own pose
// T0 = FK(q0), millimetres from the target; the target is approached along the straight path
// from T0 (position linear, rotation about one axis) in steps of at most kTrackStepM /
// kTrackStepRad with kTrackNewtonSteps corrections each, so a branch follows its own solution
// instead of jumping to a neighbour where the nominal seed lies near a fold (in the measurement
// above: 120 samples missed without tracking, 62 with it, for ~3x the Newton steps).
constexpr double kTrackStepM = 2e-3;
constexpr double kTrackStepRad = 2e-3;
constexpr int kMaxTrackSteps = 64;
constexpr int kTrackNewtonSteps = 2;

// Moves *q from the seed onto the TCP pose (R_t, p_t): tracking, then Newton steps until the
// pose is within refine_tolerance. Returns whether it was reached; *iterations counts the Newton
// steps taken (tracking included).
bool Refine(const UrModel& model, const Matrix3d& R_t, const Vector3d& p_t, const IkOptions& o,
            Ur10Data* data, Vector6d* q, int* iterations) {
  ComputeForwardKinematics(model, *q, data);
  const Matrix3d R0 = data->R_BE;
  const Vector3d p0 = data->p_BE;
  const Eigen::AngleAxisd turn(Matrix3d(R_t * R0.transpose()));
  const Vector3d dp = p_t - p0;
  const double reach = std::max(dp.norm() / kTrackStepM, turn.angle() / kTrackStepRad);
  const int steps = std::clamp(static_cast<int>(std::ceil(reach)), 1, kMaxTrackSteps);
  int taken = 0;
  for (int j = 1; j < steps; ++j) {
    const double lambda = static_cast<double>(j) / steps;
    const Vector3d p = p0 + lambda * dp;
    const Matrix3d R =
        Eigen::AngleAxisd(lambda * turn.angle(), turn.axis()).toRotationMatrix() * R0;
    for (int n = 0; n < kTrackNewtonSteps; ++n, ++taken) NewtonStep(model, R, p, true, data, q);
  }
  for (int it = 0;; ++it) {
    const bool last = it == o.max_refine_iterations || !q->allFinite();
    const PoseErrors err = NewtonStep(model, R_t, p_t, !last, data, q);
    *iterations = taken + it;
    if (err.position <= o.refine_tolerance && err.rotation <= o.refine_tolerance) return true;
    if (last) return false;
  }
}

// Invalidates branch k of *sol with `why`.
void Drop(int k, IkFailure why, IkSolutions* sol) {
  sol->valid[k] = false;
  sol->why[k] = why;
  sol->q[k].setConstant(kNaN);
  --sol->count;
}

// Refines every valid branch of *sol (the seeds) on the model's own FK. A seed from beyond the
// nominal reach that does not converge lies beyond the calibrated reach too: its `beyond` reason.
void RefineBranches(const UrModel& model, const Eigen::Ref<const Matrix4d>& T_target,
                    const IkOptions& o, const std::array<IkFailure, kNumIkBranches>& beyond,
                    IkSolutions* sol) {
  Ur10Data data(model);
  const Matrix3d R_t = T_target.topLeftCorner<3, 3>();
  const Vector3d p_t = T_target.topRightCorner<3, 1>();
  for (int k = 0; k < kNumIkBranches; ++k) {
    if (!sol->valid[k]) continue;
    if (!Refine(model, R_t, p_t, o, &data, &sol->q[k], &sol->refine_iterations[k])) {
      Drop(k, beyond[k] != IkFailure::kNone ? beyond[k] : IkFailure::kNotConverged, sol);
      continue;
    }
    for (int i = 0; i < kNumJoints; ++i) sol->q[k][i] = WrapToPi(sol->q[k][i]);
  }
}

// Two refined branches on one solution (modulo 2π, within kDuplicateRad): near a nominal fold
// the seed of one lay on the other's side. The branch BranchOf does not name is dropped (of two
// such, the later one), as kDuplicate.
constexpr double kDuplicateRad = 1e-9;

void DropDuplicates(const UrModel& model, IkSolutions* sol) {
  for (int k = 0; k < kNumIkBranches; ++k) {
    for (int j = 0; j < k && sol->valid[k]; ++j) {
      if (!sol->valid[j]) continue;
      double d = 0.0;
      for (int i = 0; i < kNumJoints; ++i) {
        d = std::max(d, std::abs(std::remainder(sol->q[k][i] - sol->q[j][i], 2.0 * kPi)));
      }
      if (d > kDuplicateRad) continue;
      const bool j_named = BranchIndex(BranchOf(model, sol->q[j])) == j;
      const bool k_named = BranchIndex(BranchOf(model, sol->q[k])) == k;
      Drop(k_named && !j_named ? j : k, IkFailure::kDuplicate, sol);
    }
  }
}

}  // namespace

int BranchIndex(const IkBranch& b) {
  return 4 * (b.shoulder < 0) + 2 * (b.wrist < 0) + (b.elbow < 0);
}

IkBranch BranchFromIndex(int index) {
  assert(index >= 0 && index < kNumIkBranches);
  return IkBranch{(index & 4) ? -1 : 1, (index & 2) ? -1 : 1, (index & 1) ? -1 : 1};
}

std::string_view ToString(const IkBranch& branch) { return kBranchNames[BranchIndex(branch)]; }

IkBranch IkBranchFromString(std::string_view name) {
  for (int k = 0; k < kNumIkBranches; ++k) {
    if (kBranchNames[k] == name) return BranchFromIndex(k);
  }
  std::string list;
  for (int k = 0; k < kNumIkBranches; ++k) {
    if (k > 0) list += k + 1 == kNumIkBranches ? " or " : ", ";
    list += "'" + std::string(kBranchNames[k]) + "'";
  }
  throw std::invalid_argument("ik branch: expected " + list + ", got '" + std::string(name) + "'");
}

std::string_view ToString(IkFailure failure) {
  return common::NameOf<IkFailure>(kIkFailureNames, failure);
}

IkFailure IkFailureFromString(std::string_view name) {
  return common::ValueOf<IkFailure>(kIkFailureNames, name, "ik failure");
}

bool IsSingular(IkFailure f) {
  return f == IkFailure::kWristSingular || f == IkFailure::kShoulderSingular ||
         f == IkFailure::kElbowSingular;
}

IkBranch BranchOf(const UrModel& model, const Eigen::Ref<const Vector6d>& q) {
  const Geometry g = GeometryOf(model);
  const double t2 = q[1] + g.offset[1];
  const double t3 = q[2] + g.offset[2];
  const double t4 = q[3] + g.offset[3];
  const double t5 = q[4] + g.offset[4];
  // x1 · p5 (frame 1's x axis against the wrist centre): −shoulder · ρ (see SolveShoulder).
  const double x1_p5 =
      g.a2 * std::cos(t2) + g.a3 * std::cos(t2 + t3) + g.d5 * std::sin(t2 + t3 + t4);
  return IkBranch{x1_p5 <= 0.0 ? 1 : -1, std::sin(t5) >= 0.0 ? 1 : -1,
                  std::sin(t3) >= 0.0 ? 1 : -1};
}

bool IkOptions::IsValid(std::string* why) const {
  auto fail = [why](const char* field, const char* expected, double got) {
    if (why)
      *why = std::string("IkOptions.") + field + ": expected " + expected + ", got " + Num(got);
    return false;
  };
  if (!std::isfinite(wrist_singular_q6_rad)) {
    return fail("wrist_singular_q6_rad", "a finite angle", wrist_singular_q6_rad);
  }
  const std::array<std::pair<const char*, double>, 3> tolerances{
      {{"wrist_singular_tolerance", wrist_singular_tolerance},
       {"fold_singular_tolerance", fold_singular_tolerance},
       {"reach_tolerance", reach_tolerance}}};
  for (const auto& [field, v] : tolerances) {
    if (!(v >= 0.0 && v < 1.0)) return fail(field, "a value in [0, 1)", v);
  }
  if (max_refine_iterations < 0 || max_refine_iterations > 1000) {
    return fail("max_refine_iterations", "an integer in [0, 1000]", max_refine_iterations);
  }
  if (!(refine_tolerance > 0.0 && refine_tolerance < 1.0)) {
    return fail("refine_tolerance", "a value in (0, 1)", refine_tolerance);
  }
  return true;
}

bool HasClosedFormGeometry(const UrModel& model) {
  if (model.calibration) return false;
  constexpr std::array<double, kNumJoints> kAlpha{kPi / 2, 0.0, 0.0, kPi / 2, -kPi / 2, 0.0};
  constexpr double kAlphaTol = 1e-15;
  const auto& dh = model.dh;
  for (int i = 0; i < kNumJoints; ++i) {
    if (!(std::abs(dh[i].alpha_rad - kAlpha[i]) <= kAlphaTol)) return false;
  }
  return dh[0].a_m == 0.0 && dh[3].a_m == 0.0 && dh[4].a_m == 0.0 && dh[5].a_m == 0.0 &&
         dh[1].d_m == 0.0 && dh[2].d_m == 0.0;
}

IkSolutions SolveIk(const UrModel& model, const Eigen::Ref<const Matrix4d>& T_base_tcp,
                    const IkOptions& options) {
  if (!options.IsValid(nullptr)) {
    std::string why;
    options.IsValid(&why);
    throw std::invalid_argument(why);
  }
  RequirePose(T_base_tcp);
  RequireArmLengths(model);
  // The flange in the DH base: T06 = T_0B · T_B_tcp · T_tool_flange.
  Matrix4d T_B_flange;
  T_B_flange.noalias() = T_base_tcp * RigidInverse(model.T_flange_tool);
  Matrix4d T06;
  T06.noalias() = RigidInverse(model.BaseTransform()) * T_B_flange;
  IkSolutions sol;
  const bool closed_form = HasClosedFormGeometry(model);
  const Seeding seeding =
      closed_form ? Seeding{options.reach_tolerance, 0.0}
                  : Seeding{std::max(options.reach_tolerance, kSeedReachMargin), kSeedMinSine};
  std::array<IkFailure, kNumIkBranches> beyond;
  ClosedForm(GeometryOf(model), T06, options, seeding, &sol, &beyond);
  if (closed_form || sol.count == 0) return sol;

  RefineBranches(model, T_base_tcp, options, beyond, &sol);
  DropDuplicates(model, &sol);
  return sol;
}

bool NearestEquivalent(const UrModel& model, const Eigen::Ref<const Vector6d>& q,
                       const Eigen::Ref<const Vector6d>& q_seed, Vector6d* q_out) {
  bool ok = true;
  for (int i = 0; i < kNumJoints; ++i) {
    // The equivalent nearest the seed; outside the limits, the equivalent within them nearest
    // that one (the largest below q_max, or the smallest above q_min).
    const double nearest = q_seed[i] + std::remainder(q[i] - q_seed[i], 2.0 * kPi);
    double v = nearest;
    if (v > model.q_max_rad[i]) v -= 2.0 * kPi * std::ceil((v - model.q_max_rad[i]) / (2.0 * kPi));
    if (v < model.q_min_rad[i]) v += 2.0 * kPi * std::ceil((model.q_min_rad[i] - v) / (2.0 * kPi));
    if (v > model.q_max_rad[i] || v < model.q_min_rad[i]) {
      ok = false;
      v = nearest;
    }
    (*q_out)[i] = v;
  }
  return ok;
}

void ShiftToSeed(const UrModel& model, const Eigen::Ref<const Vector6d>& q_seed,
                 IkSolutions* solutions) {
  IkSolutions& sol = *solutions;
  for (int k = 0; k < kNumIkBranches; ++k) {
    if (!sol.valid[k]) continue;
    Vector6d shifted;
    if (NearestEquivalent(model, sol.q[k], q_seed, &shifted)) {
      sol.q[k] = shifted;
    } else {
      sol.valid[k] = false;
      sol.why[k] = IkFailure::kOutsideJointLimits;
      sol.q[k].setConstant(kNaN);
      --sol.count;
    }
  }
}

IkNearest NearestBranch(const UrModel& model, const Eigen::Ref<const Matrix4d>& T_base_tcp,
                        const Eigen::Ref<const Vector6d>& q_seed, const IkOptions& options) {
  for (int i = 0; i < kNumJoints; ++i) {
    if (!std::isfinite(q_seed[i])) {
      throw std::invalid_argument("q_seed[" + std::to_string(i) +
                                  "]: expected a finite angle, got " + Num(q_seed[i]));
    }
  }
  IkOptions o = options;
  o.wrist_singular_q6_rad = q_seed[5];
  IkSolutions sol = SolveIk(model, T_base_tcp, o);
  ShiftToSeed(model, q_seed, &sol);
  IkNearest best;
  best.why = sol.why[0];
  for (int k = 0; k < kNumIkBranches; ++k) {
    if (!sol.valid[k]) continue;
    const double d = (sol.q[k] - q_seed).norm();
    if (d < best.distance_rad) {
      best.valid = true;
      best.index = k;
      best.branch = BranchFromIndex(k);
      best.q = sol.q[k];
      best.why = sol.why[k];
      best.distance_rad = d;
    }
  }
  return best;
}

}  // namespace lyapac::ur
