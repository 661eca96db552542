#include "ur/actuator.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

namespace lyapac::ur {

namespace {

constexpr std::array<std::string_view, 4> kPresetNames = {"exact", "ideal", "ur-cb3",
                                                          "ur-e-series"};

bool Fail(std::string* why, const std::string& field, const std::string& expected, double got) {
  if (why)
    *why = "plant.actuator." + field + ": expected " + expected + ", got " + std::to_string(got);
  return false;
}

// ∫₀ʰ v for v̇ = (c − v)/τ with c(t) = c0 + ċ t, v(0) = v0; *v_end = v(h). τ = 0: v = c.
double TrackLinear(double c0, double cdot, double v0, double tau, double h, double* v_end) {
  if (tau <= 0.0) {
    *v_end = c0 + cdot * h;
    return c0 * h + 0.5 * cdot * h * h;
  }
  // v(t) = c(t) − ċτ + (v0 − c0 + ċτ) e^{−t/τ}.
  const double k = v0 - c0 + cdot * tau;
  const double decay = std::exp(-h / tau);
  *v_end = c0 + cdot * h - cdot * tau + k * decay;
  return c0 * h + 0.5 * cdot * h * h - cdot * tau * h + k * tau * (1.0 - decay);
}

}  // namespace

bool ActuatorModel::IsValid(std::string* why) const {
  auto finite_nonneg = [&](double v, const char* field) {
    return (v >= 0.0 && std::isfinite(v)) || Fail(why, field, "a finite value >= 0", v);
  };
  if (!finite_nonneg(command_quantum_rad_s, "command_quantum_rad_s") ||
      !finite_nonneg(accel_rad_s2, "accel_rad_s2") ||
      !finite_nonneg(time_constant_s, "time_constant_s") ||
      !finite_nonneg(noise_rad, "noise_rad")) {
    return false;
  }
  if (latency_periods < 0 || latency_periods >= 16) {
    return Fail(why, "latency_periods", "0..15", latency_periods);
  }
  if (!(jitter_fraction >= 0.0 && jitter_fraction < 0.5)) {
    return Fail(why, "jitter_fraction", "0 <= j < 0.5", jitter_fraction);
  }
  if (!(speed_scaling > 0.0 && speed_scaling <= 1.0)) {
    return Fail(why, "speed_scaling", "0 < s <= 1", speed_scaling);
  }
  return true;
}

std::span<const std::string_view> ActuatorPresetNames() { return kPresetNames; }

ActuatorModel ActuatorPreset(std::string_view name) {
  ActuatorModel m;
  m.name = std::string(name);
  if (name == "exact") return m;
  // Every other preset is an arm behind the URScript wire: the line's 6 decimals, and speedj's
  // ramp at the loop's default acceleration (robot/control_loop.h speedj_accel_rad_s2).
  m.command_quantum_rad_s = 1e-6;
  m.accel_rad_s2 = 40.0;
  if (name == "ideal") return m;
  if (name == "ur-cb3") {
    m.latency_periods = 1;    // README "Actuator presets": the next controller tick (assumed)
    m.time_constant_s = 0.0;  // assumed: no tracking lag is modelled
    m.noise_rad = 1e-6;       // assumed
    return m;
  }
  if (name == "ur-e-series") {
    m.latency_periods = 1;    // URCL issue #86: 2–3 periods round trip at 500 Hz (one each way)
    m.time_constant_s = 0.0;  // assumed
    m.noise_rad = 1e-6;       // assumed
    return m;
  }
  std::string list;
  for (std::size_t i = 0; i < kPresetNames.size(); ++i) {
    if (i > 0) list += i + 1 == kPresetNames.size() ? " or " : ", ";
    list += "'" + std::string(kPresetNames[i]) + "'";
  }
  throw std::invalid_argument("plant.actuator: expected " + list + ", got '" + std::string(name) +
                              "'");
}

namespace {

// The double nearest to n·quantum whose exact binary value is not below n·quantum in magnitude:
// a formatter that truncates the exact value to the grid (ur_io/script: URScript's 6 decimals,
// quantum 10⁻⁶) then writes n itself. The grid is that of the integer scale 1/quantum (10⁶):
// x = n / scale is correctly rounded, and fma gives the sign of x·scale − n exactly.
double GridValue(double n, double quantum) {
  if (n == 0.0) return 0.0;
  const double scale = std::nearbyint(1.0 / quantum);
  double x = n / scale;
  const double residual = std::fma(x, scale, -n);
  if (residual != 0.0 && std::signbit(residual) != std::signbit(n)) {
    x = std::nextafter(x, std::copysign(INFINITY, n));
  }
  return x;
}

}  // namespace

double QuantizeSpeed(double u, double quantum, double limit) {
  if (!(quantum > 0.0)) return u;
  const double bound = std::abs(limit);
  double n = std::nearbyint(u / quantum);
  for (int i = 0; i < 3 && std::abs(GridValue(n, quantum)) > bound; ++i) {
    n -= std::copysign(1.0, n);  // toward zero until the executed speed is within the limit
  }
  return GridValue(n, quantum);
}

void IntegrateActuatorPeriod(double accel_rad_s2, double time_constant_s, const Vector6d& c0,
                             const Vector6d& v0, const Vector6d& target, double h, Vector6d* c1,
                             Vector6d* v1, Vector6d* displacement) {
  const Vector6d delta = target - c0;
  const double lead = delta.cwiseAbs().maxCoeff();
  // The ramp's duration: all joints reach the target together, at a for the largest change.
  const double tau_r = accel_rad_s2 > 0.0 && lead > 0.0 ? lead / accel_rad_s2 : 0.0;
  const double t1 = std::min(tau_r, h);
  for (int j = 0; j < kNumJoints; ++j) {
    const double slope = tau_r > 0.0 ? delta[j] / tau_r : 0.0;
    double v_mid = 0.0, v_end = 0.0;
    double d = TrackLinear(c0[j], slope, v0[j], time_constant_s, t1, &v_mid);
    const double c_mid = t1 < tau_r ? c0[j] + slope * t1 : target[j];
    d += TrackLinear(c_mid, 0.0, v_mid, time_constant_s, h - t1, &v_end);
    (*c1)[j] = c_mid;
    (*v1)[j] = v_end;
    (*displacement)[j] = d;
  }
}

Vector6d AverageSpeedOfRamp(const Vector6d& u_prev, const Vector6d& u, double a, double T) {
  if (!(a > 0.0)) return u;
  const Vector6d delta = u - u_prev;
  const double tau = delta.cwiseAbs().maxCoeff() / a;
  return u - delta * (tau / (2.0 * T));
}

namespace {

// m = aT (1 − √(1 − 2n/(aT))) for n ≤ aT/2, written as 2n / (1 + √(1 − 2n/(aT))) (no
// cancellation for small n).
double LargestChange(double n, double a, double T) {
  const double r = 1.0 - 2.0 * n / (a * T);
  return 2.0 * n / (1.0 + std::sqrt(std::max(r, 0.0)));
}

}  // namespace

bool CommandForAverageSpeed(const Vector6d& u_prev, const Vector6d& v, double a, double T,
                            Vector6d* u) {
  const Vector6d eta = v - u_prev;
  const double n = eta.cwiseAbs().maxCoeff();
  if (!(a > 0.0)) {
    *u = v;
    return true;
  }
  if (n > 0.5 * a * T) return false;
  const double m = LargestChange(n, a, T);
  *u = u_prev + eta / (1.0 - m / (2.0 * a * T));
  return true;
}

double RampSpeedMargin(double rho, double a, double T) {
  if (!(a > 0.0) || !(rho > 0.0)) return 0.0;
  const double x = LargestChange(std::min(rho, 0.5 * a * T), a, T) / (2.0 * a * T);
  return rho * x / (1.0 - x);
}

ActuatorSim::ActuatorSim(const ActuatorModel& model, double sample_time_s, const Vector6d& q0,
                         std::uint64_t seed)
    : model_(model), T_(sample_time_s), q_(q0), rng_(seed) {
  std::string why;
  if (!model_.IsValid(&why)) throw std::invalid_argument(why);
  if (!(T_ > 0.0)) throw std::invalid_argument("sample_time_s: expected a value > 0");
  v_.setZero();
  c_.setZero();
  for (Vector6d& p : pending_) p.setZero();
}

const Vector6d& ActuatorSim::Step(const Vector6d& u_sent) {
  // The command acting now: the one written latency_periods ago (zero before the first).
  const int d = model_.latency_periods;
  pending_[(head_ + d) % kMaxLatency] = u_sent;
  const Vector6d active = pending_[head_];
  head_ = (head_ + 1) % kMaxLatency;
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const double h =
      model_.jitter_fraction > 0.0 ? T_ * (1.0 + model_.jitter_fraction * unit(rng_)) : T_;
  Vector6d displacement;
  Integrate(model_.speed_scaling * active, h, &displacement);
  q_ += displacement;
  if (model_.noise_rad > 0.0) {
    for (int j = 0; j < kNumJoints; ++j) q_[j] += model_.noise_rad * unit(rng_);
  }
  last_period_s_ = h;
  return q_;
}

void ActuatorSim::Integrate(const Vector6d& target, double h, Vector6d* displacement) {
  Vector6d c1, v1;
  IntegrateActuatorPeriod(model_.accel_rad_s2, model_.time_constant_s, c_, v_, target, h, &c1, &v1,
                          displacement);
  c_ = c1;
  v_ = v1;
}

}  // namespace lyapac::ur
