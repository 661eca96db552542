#include "scenarios/weights_file.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "controller/certified.h"

namespace lyapac::scenarios {

namespace {

using nlohmann::json;

[[noreturn]] void Fail(const std::string& source, const std::string& field,
                       const std::string& message) {
  throw std::invalid_argument("weights (" + source + "): " + field + ": " + message);
}

const json& Member(const json& j, const char* key, const std::string& field,
                   const std::string& source) {
  if (!j.is_object() || !j.contains(key)) Fail(source, field, "expected a value, got none");
  return j.at(key);
}

double Number(const json& j, const char* key, const std::string& field, const std::string& source) {
  const json& v = Member(j, key, field, source);
  if (!v.is_number()) Fail(source, field, "expected a number, got " + v.dump());
  const double x = v.get<double>();
  if (!std::isfinite(x)) Fail(source, field, "expected a finite number");
  return x;
}

std::string Text(const json& j, const char* key, const std::string& field,
                 const std::string& source) {
  const json& v = Member(j, key, field, source);
  if (!v.is_string()) Fail(source, field, "expected a string, got " + v.dump());
  return v.get<std::string>();
}

void ReadA(const json& a, const std::string& source, controller::CorrectionWeights* A) {
  if (!a.is_array() || a.size() != 6) {
    Fail(source, "A",
         "expected 6 rows, got " + (a.is_array() ? std::to_string(a.size()) : a.dump()));
  }
  for (int i = 0; i < 6; ++i) {
    const json& row = a[i];
    const std::string f = "A[" + std::to_string(i) + "]";
    if (!row.is_array() || row.size() != controller::kCorrectionFeatures) {
      Fail(source, f,
           "expected " + std::to_string(controller::kCorrectionFeatures) + " numbers, got " +
               (row.is_array() ? std::to_string(row.size()) : row.dump()));
    }
    for (int j = 0; j < controller::kCorrectionFeatures; ++j) {
      if (!row[j].is_number() || !std::isfinite(row[j].get<double>())) {
        Fail(source, f + "[" + std::to_string(j) + "]",
             "expected a finite number, got " + row[j].dump());
      }
      (*A)(i, j) = row[j].get<double>();
    }
  }
}

template <int N>
Eigen::Matrix<double, N, N> Square(const json& p, const char* key, const std::string& field,
                                   const std::string& source) {
  const json& m = Member(p, key, field, source);
  if (!m.is_array() || m.size() != N) {
    Fail(source, field, "expected " + std::to_string(N) + " rows, got " + m.dump());
  }
  Eigen::Matrix<double, N, N> out;
  for (int i = 0; i < N; ++i) {
    if (!m[i].is_array() || m[i].size() != N) {
      Fail(source, field, "expected " + std::to_string(N) + " numbers per row, got " + m[i].dump());
    }
    for (int j = 0; j < N; ++j) {
      if (!m[i][j].is_number()) Fail(source, field, "expected numbers, got " + m[i][j].dump());
      out(i, j) = m[i][j].get<double>();
    }
  }
  return out;
}

template <typename M>
json SquareJson(const M& m) {
  json rows = json::array();
  for (int i = 0; i < m.rows(); ++i) {
    json row = json::array();
    for (int j = 0; j < m.cols(); ++j) row.push_back(m(i, j));
    rows.push_back(row);
  }
  return rows;
}

void ReadProvenance(const json& p, const std::string& source, controller::CorrectionProvenance* o) {
  o->model = Text(p, "model", "provenance.model", source);
  o->sample_time_s = Number(p, "sample_time_s", "provenance.sample_time_s", source);
  o->scenario_name = Text(p, "scenario_name", "provenance.scenario_name", source);
  o->scenario_hash = Text(p, "scenario_hash", "provenance.scenario_hash", source);
  const json& seed = Member(p, "seed", "provenance.seed", source);
  if (!seed.is_number_unsigned()) Fail(source, "provenance.seed", "expected an unsigned integer");
  o->seed = seed.get<std::uint64_t>();
  o->git_revision = Text(p, "git_revision", "provenance.git_revision", source);
  o->optimum_cost = Number(p, "optimum_cost", "provenance.optimum_cost", source);
  o->optimum_horizon_s = Number(p, "optimum_horizon_s", "provenance.optimum_horizon_s", source);
  const json& prior = Member(p, "prior", "provenance.prior", source);
  o->prior_feedback_gain_1_s =
      Number(prior, "feedback_gain_1_s", "provenance.prior.feedback_gain_1_s", source);
  o->prior_nullspace_sigma_gain =
      Number(prior, "nullspace_sigma_gain", "provenance.prior.nullspace_sigma_gain", source);
  o->prior_speed_fraction =
      Number(prior, "prior_speed_fraction", "provenance.prior.prior_speed_fraction", source);
  o->Q = Square<3>(p, "Q", "provenance.Q", source);
  o->R = Square<6>(p, "R", "provenance.R", source);
  o->feedforward = Text(p, "feedforward", "provenance.feedforward", source);
  o->reference = Text(p, "reference", "provenance.reference", source);
  const json& settings = Member(p, "settings", "provenance.settings", source);
  o->settings = settings.dump();
}

}  // namespace

controller::TrainedCorrection ParseWeightsJson(const std::string& text, const std::string& source) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    Fail(source, "(file)", std::string("expected JSON, got a parse error: ") + e.what());
  }
  if (!j.is_object()) Fail(source, "(file)", "expected a JSON object");
  if (Text(j, "format", "format", source) != "lyapac-weights") {
    Fail(source, "format",
         "expected 'lyapac-weights', got '" + j["format"].get<std::string>() + "'");
  }
  const json& version = Member(j, "version", "version", source);
  if (!version.is_number_integer() || version.get<int>() != 1) {
    Fail(source, "version", "expected 1, got " + version.dump());
  }
  if (Text(j, "controller", "controller", source) != "ac-certified") {
    Fail(source, "controller",
         "expected 'ac-certified', got '" + j["controller"].get<std::string>() + "'");
  }
  controller::TrainedCorrection c;
  const json& gate = Member(j, "gate_m", "gate_m", source);
  if (!gate.is_array() || gate.size() != 2 || !gate[0].is_number() || !gate[1].is_number()) {
    Fail(source, "gate_m", "expected [low, high], got " + gate.dump());
  }
  c.gate_low_m = gate[0].get<double>();
  c.gate_high_m = gate[1].get<double>();
  const json& phase = Member(j, "phase", "phase", source);
  c.phase_rate_rad_s = Number(phase, "rate_rad_s", "phase.rate_rad_s", source);
  c.phase_offset_rad = Number(phase, "offset_rad", "phase.offset_rad", source);
  ReadA(Member(j, "A", "A", source), source, &c.A);
  ReadProvenance(Member(j, "provenance", "provenance", source), source, &c.provenance);
  std::string why;
  if (!c.IsValid(&why)) throw std::invalid_argument("weights (" + source + "): " + why);
  c.source = source;
  return c;
}

controller::TrainedCorrection LoadWeightsFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument("ac_certified.weights: cannot read '" + path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  return ParseWeightsJson(ss.str(), path);
}

std::string WeightsToJson(const controller::TrainedCorrection& c, const std::string& training) {
  json j = json::object();
  j["format"] = "lyapac-weights";
  j["version"] = 1;
  j["controller"] = "ac-certified";
  j["features"] =
      "phi = (1, e, |e| e, s, e (x) s) (55), s = (sin q1..q5, cos q1..q5, sin(w t + phi0), "
      "cos(w t + phi0)); correction = clip((|e| - gate_m[0])/(gate_m[1] - gate_m[0]), 0, 1) A phi "
      "[rad/s] (controller/trained_correction.h)";
  j["gate_m"] = {c.gate_low_m, c.gate_high_m};
  j["phase"] = {{"rate_rad_s", c.phase_rate_rad_s}, {"offset_rad", c.phase_offset_rad}};
  json a = json::array();
  for (int i = 0; i < 6; ++i) {
    json row = json::array();
    for (int k = 0; k < controller::kCorrectionFeatures; ++k) row.push_back(c.A(i, k));
    a.push_back(row);
  }
  j["A"] = a;
  const controller::CorrectionProvenance& p = c.provenance;
  j["provenance"] = {{"model", p.model},
                     {"sample_time_s", p.sample_time_s},
                     {"scenario_name", p.scenario_name},
                     {"scenario_hash", p.scenario_hash},
                     {"seed", p.seed},
                     {"git_revision", p.git_revision},
                     {"optimum_cost", p.optimum_cost},
                     {"optimum_horizon_s", p.optimum_horizon_s},
                     {"prior",
                      {{"feedback_gain_1_s", p.prior_feedback_gain_1_s},
                       {"nullspace_sigma_gain", p.prior_nullspace_sigma_gain},
                       {"prior_speed_fraction", p.prior_speed_fraction}}},
                     {"Q", SquareJson(p.Q)},
                     {"R", SquareJson(p.R)},
                     {"feedforward", p.feedforward},
                     {"reference", p.reference},
                     {"settings", p.settings.empty() ? json::object() : json::parse(p.settings)}};
  j["training"] = training.empty() ? json::object() : json::parse(training);
  // nlohmann writes doubles round-trip exact (shortest representation that parses back).
  return j.dump(1) + "\n";
}

namespace {

// Model, T and the reference's phase (what φ's inputs mean).
void CheckPlant(const controller::TrainedCorrection& c, const controller::RunSpec& run) {
  const std::string model(ur::ToString(run.model.type));
  const double T = run.common.sample_time_s;
  const double w = run.reference.angular_speed_rad_s;
  const double phi = run.reference.phase_rad;
  const bool phased = run.reference.type == controller::TrajectoryType::kEllipse ||
                      run.reference.type == controller::TrajectoryType::kCircle;
  const bool same = c.provenance.model == model && c.provenance.sample_time_s == T &&
                    (!phased || (c.phase_rate_rad_s == w && c.phase_offset_rad == phi)) &&
                    (phased || c.phase_rate_rad_s == 0.0);
  if (same) return;
  std::ostringstream m;
  m.precision(17);
  m << "ac_certified.weights (" << c.source << "): trained for model " << c.provenance.model
    << ", T = " << c.provenance.sample_time_s << " s, reference phase " << c.phase_rate_rad_s
    << " t + " << c.phase_offset_rad << "; the run has model " << model << ", T = " << T
    << " s, reference phase ";
  if (phased) {
    m << w << " t + " << phi;
  } else {
    m << "none (" << controller::ToString(run.reference.type) << ")";
  }
  m << ": train weights for this scenario (lyapac train)";
  throw std::invalid_argument(m.str());
}

// The prior the correction is added to.
void CheckPrior(const controller::TrainedCorrection& c, const controller::RunSpec& run) {
  const auto& o = run.options.Get<controller::CertifiedOptions>();
  const controller::CorrectionProvenance& p = c.provenance;
  if (p.prior_feedback_gain_1_s == o.feedback_gain_1_s &&
      p.prior_nullspace_sigma_gain == o.nullspace_sigma_gain &&
      p.prior_speed_fraction == o.prior_speed_fraction) {
    return;
  }
  std::ostringstream m;
  m.precision(17);
  m << "ac_certified.weights (" << c.source << "): fitted on top of the prior with "
    << "feedback_gain_1_s = " << p.prior_feedback_gain_1_s
    << ", nullspace_sigma_gain = " << p.prior_nullspace_sigma_gain
    << ", prior_speed_fraction = " << p.prior_speed_fraction << "; the run has "
    << o.feedback_gain_1_s << ", " << o.nullspace_sigma_gain << ", " << o.prior_speed_fraction
    << ": train with the run's ac_certified options";
  throw std::invalid_argument(m.str());
}

// The problem the labels came from: Q, R, the feed-forward rule, the reference.
void CheckProblem(const controller::TrainedCorrection& c, const controller::RunSpec& run) {
  const controller::CorrectionProvenance& p = c.provenance;
  const std::string ff(controller::ToString(run.feedforward));
  const std::string ref = controller::TrainingReference(run.reference);
  std::string what;
  if (p.Q != run.common.Q) what += " cost.Q,";
  if (p.R != run.common.R) what += " cost.R,";
  if (p.feedforward != ff) what += " feedforward ('" + p.feedforward + "' vs '" + ff + "'),";
  if (p.reference != ref) what += " reference ('" + p.reference + "' vs '" + ref + "'),";
  if (what.empty()) return;
  what.pop_back();
  throw std::invalid_argument("ac_certified.weights (" + c.source +
                              "): trained on another problem, it differs in" + what +
                              ": train weights for this scenario (lyapac train)");
}

}  // namespace

void CheckWeightsMatch(const controller::TrainedCorrection& c, const controller::RunSpec& run) {
  CheckPlant(c, run);
  CheckPrior(c, run);
  CheckProblem(c, run);
}

std::string Fnv1a64Hex(const std::string& text) {
  std::uint64_t h = 14695981039346656037ull;  // FNV-1a 64 offset basis
  for (unsigned char ch : text) {
    h ^= ch;
    h *= 1099511628211ull;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

}  // namespace lyapac::scenarios
