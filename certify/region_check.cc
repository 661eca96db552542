#include "certify/region_check.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "certify/certify.h"
#include "ur/kinematics.h"

namespace lyapac::certify {

namespace {

bool InBox(const lyapunov::RegionSpec& region, const Vector6d& q) {
  return (q.array() >= region.q_min_rad.array()).all() &&
         (q.array() <= region.q_max_rad.array()).all();
}

}  // namespace

RegionCheck CheckRegion(const lyapunov::RegionSpec& region, const ur::UrModel& model,
                        const std::vector<controller::StepRecord>& steps, double radius_m) {
  RegionCheck c;
  c.steps = static_cast<int>(steps.size());
  std::vector<char> covered(steps.size(), 0);
  for (size_t k = 0; k < steps.size(); ++k) {
    const auto& r = steps[k];
    const bool in_box = InBox(region, r.q);
    if (in_box && !c.first_in_box_s) c.first_in_box_s = r.t;
    covered[k] = (in_box && r.e_norm <= region.error_max_m) || r.e_norm < radius_m;
  }
  // The last uncovered step; covered from the one after it.
  int last_uncovered = -1;
  for (int k = c.steps - 1; k >= 0; --k) {
    if (!covered[k]) {
      last_uncovered = k;
      break;
    }
  }
  int first_covered = -1;
  for (int k = 0; k < c.steps; ++k) {
    if (covered[k]) {
      first_covered = k;
      break;
    }
  }
  if (first_covered >= 0) {
    for (int k = first_covered; k <= last_uncovered; ++k) {
      if (covered[k] && k + 1 < c.steps && !covered[k + 1]) ++c.uncovered_after_entry;
    }
  }
  if (last_uncovered + 1 < c.steps) {
    c.covered_from_step = last_uncovered + 1;
    c.covered_from_s = steps[*c.covered_from_step].t;
  }
  ur::Ur10Data data(model);
  c.min_sigma_after_entry = std::numeric_limits<double>::infinity();
  c.q_min_seen.setConstant(std::numeric_limits<double>::infinity());
  c.q_max_seen.setConstant(-std::numeric_limits<double>::infinity());
  const int from = c.covered_from_step.value_or(c.steps);
  for (int k = from; k < c.steps; ++k) {
    ur::ComputeKinematics(model, steps[k].q, &data);
    const Eigen::JacobiSVD<Matrix36d> svd(data.J_position);
    c.min_sigma_after_entry = std::min(c.min_sigma_after_entry, svd.singularValues()[2]);
    c.max_error_after_entry_m = std::max(c.max_error_after_entry_m, steps[k].e_norm);
    c.q_min_seen = c.q_min_seen.cwiseMin(steps[k].q);
    c.q_max_seen = c.q_max_seen.cwiseMax(steps[k].q);
  }
  return c;
}

lyapunov::RunCoverage RunCoverageOf(const lyapunov::Certificate& c, const std::string& controller,
                                    const std::vector<RunState>& run) {
  lyapunov::RunCoverage r;
  r.controller = controller;
  r.t0_s = run.empty() ? 0.0 : run.front().t;
  r.sample_time_s = c.filter.sample_time_s;
  r.step_status.reserve(run.size());
  // The ball's invariance rests on the filter being feasible, which (P2) proves on the region
  // only: a step inside the ball counts when q is in the region too.
  for (const RunState& x : run) {
    const bool in_region = lyapunov::InCertifiedRegion(c, x.q);
    if (x.e_norm < c.radius_m && in_region) {
      r.step_status.push_back('b');
    } else if (x.e_norm <= c.region.error_max_m && in_region) {
      r.step_status.push_back('r');
    } else {
      r.step_status.push_back('-');
    }
  }
  lyapunov::SummarizeRunCoverage(&r);
  return r;
}

lyapunov::CertifiedRate CertifiedRateOf(const lyapunov::Certificate& c,
                                        const lyapunov::RunCoverage& coverage,
                                        const std::vector<RunState>& run) {
  (void)coverage;
  lyapunov::CertifiedRate rate;
  if (run.empty() || !(rate.target_m > c.radius_m)) return rate;
  rate.computed = true;
  // The filter's first state; behind a latency of d periods the predicted ‖ê(d)‖, which the
  // measured ‖e(d)‖ exceeds by at most J̄ √6 d W̄ (lyapunov_filter.h), added, rounded up.
  const auto& f = c.filter;
  rate.from_error_m = run.front().e_norm;
  if (f.latency_periods > 0) {
    const double slack = f.jacobian_bound * std::sqrt(6.0) * f.latency_periods *
                         f.residual_bound_rad * (1.0 + 1e-12);
    rate.from_error_m = std::nextafter(rate.from_error_m + slack, INFINITY);
  }
  rate.steps = lyapunov::CertifiedSteps(c.filter, rate.from_error_m, rate.target_m);
  rate.t_cert_s = static_cast<double>(rate.steps) * c.filter.sample_time_s;
  // The run's own time to ‖e‖ < target for good: the step after the last one at or above it.
  std::size_t last_above = run.size();
  for (std::size_t k = 0; k < run.size(); ++k) {
    if (run[k].measured() >= rate.target_m) last_above = k;
  }
  if (last_above == run.size()) {
    rate.measured_s = 0.0;
  } else if (last_above + 1 < run.size()) {
    rate.measured_s = run[last_above + 1].t - run.front().t;
  } else {
    rate.measured_s = std::numeric_limits<double>::quiet_NaN();
  }
  return rate;
}

lyapunov::RegionVolume SampleRegionVolume(const lyapunov::Certificate& c, long long samples,
                                          std::uint64_t seed) {
  lyapunov::RegionVolume v;
  v.samples = samples;
  v.seed = seed;
  if (samples <= 0) return v;
  std::mt19937_64 rng(seed);
  ur::Ur10Data data(c.model);
  const double s = c.region.sigma_min_m;
  Vector6d q;
  for (long long i = 0; i < samples; ++i) {
    for (int j = 0; j < kNumJoints; ++j) {
      const double u = static_cast<double>(rng() >> 11) * 0x1p-53;
      q[j] = c.region.q_min_rad[j] + u * (c.region.q_max_rad[j] - c.region.q_min_rad[j]);
    }
    const bool in = lyapunov::InCertifiedRegion(c, q);
    v.proved += in;
    ur::ComputeKinematics(c.model, q, &data);
    if (Eigen::JacobiSVD<Matrix36d>(data.J_position).singularValues()[2] >= s) {
      ++v.regular;
      v.proved_regular += in;
    }
  }
  if (v.regular == 0) {
    v.fraction = v.fraction_lo = v.fraction_hi = std::numeric_limits<double>::quiet_NaN();
    return v;
  }
  // The 95 % Wilson score interval of a binomial proportion (z = 1.96).
  const double n = static_cast<double>(v.regular), p = v.proved_regular / n, z = 1.96;
  const double centre = (p + z * z / (2 * n)) / (1 + z * z / n);
  const double half = z * std::sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n);
  v.fraction = p;
  v.fraction_lo = std::max(0.0, centre - half);
  v.fraction_hi = std::min(1.0, centre + half);
  return v;
}

nlohmann::json ToJson(const RegionCheck& c) {
  auto opt = [](const auto& v) { return v ? nlohmann::json(*v) : nlohmann::json(); };
  auto vec = [](const Vector6d& v) { return std::vector<double>(v.data(), v.data() + 6); };
  nlohmann::json j;
  j["steps"] = c.steps;
  j["covered_from_step"] = opt(c.covered_from_step);
  j["covered_from_s"] = opt(c.covered_from_s);
  j["covered_to_the_end"] = c.covered_from_step.has_value();
  j["reentries"] = c.uncovered_after_entry;
  j["first_in_box_s"] = opt(c.first_in_box_s);
  const bool any = c.covered_from_step.has_value() && *c.covered_from_step < c.steps;
  j["min_sigma_after_entry_m"] = any ? nlohmann::json(c.min_sigma_after_entry) : nlohmann::json();
  j["max_error_after_entry_m"] = c.max_error_after_entry_m;
  j["q_min_seen_rad"] = any ? nlohmann::json(vec(c.q_min_seen)) : nlohmann::json();
  j["q_max_seen_rad"] = any ? nlohmann::json(vec(c.q_max_seen)) : nlohmann::json();
  return j;
}

}  // namespace lyapac::certify
