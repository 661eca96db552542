#include "verify/gap_shard.h"

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <stdexcept>
#include <utility>
#include <vector>

namespace lyapac::verify {

using nlohmann::json;

std::string HexDouble(double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%a", v);
  return buf;
}

double DoubleFromHex(const std::string& text, const std::string& field) {
  const char* begin = text.c_str();
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(begin, &end);
  // ERANGE on a subnormal is not an error: "%a" wrote it exactly and strtod read it exactly.
  if (text.empty() || end != begin + text.size()) {
    throw std::invalid_argument(field + ": expected a hex float, got '" + text + "'");
  }
  return v;
}

namespace {

// One step of a trajectory: six hex floats separated by spaces.
std::string HexVector(const Vector6d& v) {
  std::string s;
  for (int j = 0; j < kNumJoints; ++j) s += (j ? " " : "") + HexDouble(v[j]);
  return s;
}

Vector6d VectorFromHex(const std::string& text, const std::string& field) {
  Vector6d v;
  size_t pos = 0;
  for (int j = 0; j < kNumJoints; ++j) {
    const size_t space = text.find(' ', pos);
    const bool last = j + 1 == kNumJoints;
    if (last != (space == std::string::npos)) {
      throw std::invalid_argument(field + ": expected six hex floats, got '" + text + "'");
    }
    v[j] = DoubleFromHex(text.substr(pos, last ? std::string::npos : space - pos), field);
    pos = space + 1;
  }
  return v;
}

json HexVectors(const std::vector<Vector6d>& vs) {
  json a = json::array();
  for (const Vector6d& v : vs) a.push_back(HexVector(v));
  return a;
}

std::vector<Vector6d> VectorsFromHex(const json& a, const std::string& field) {
  std::vector<Vector6d> vs;
  for (size_t k = 0; k < a.size(); ++k) {
    vs.push_back(VectorFromHex(a.at(k).get<std::string>(), field + "[" + std::to_string(k) + "]"));
  }
  return vs;
}

// Runs `read`, turning a JSON error (missing key, wrong type) into std::invalid_argument that
// names `what`.
template <class F>
decltype(auto) Reading(const std::string& what, F read) {
  try {
    return read();
  } catch (const json::exception& e) {
    throw std::invalid_argument(what + ": " + e.what());
  }
}

json SummaryJson(const solvers::Summary& s) {
  return {{"backend", std::string(solvers::ToString(s.backend))},
          {"status", std::string(solvers::ToString(s.status))},
          {"message", s.message},
          {"cost", HexDouble(s.cost)},
          {"iterations", s.iterations},
          {"solve_time_s", HexDouble(s.solve_time_s)},
          {"constraint_violation", HexDouble(s.constraint_violation)},
          {"kkt_residual", HexDouble(s.kkt_residual)},
          {"reduced_gradient", HexDouble(s.reduced_gradient)},
          {"q", HexVectors(s.solution.q)},
          {"u", HexVectors(s.solution.u)}};
}

solvers::Summary SummaryFromJson(const json& j, const std::string& f) {
  solvers::Summary s;
  s.backend = solvers::BackendFromString(j.at("backend").get<std::string>());
  s.status = solvers::SolverStatusFromString(j.at("status").get<std::string>());
  s.message = j.at("message").get<std::string>();
  s.cost = DoubleFromHex(j.at("cost").get<std::string>(), f + ".cost");
  s.iterations = j.at("iterations").get<int>();
  s.solve_time_s = DoubleFromHex(j.at("solve_time_s").get<std::string>(), f + ".solve_time_s");
  s.constraint_violation =
      DoubleFromHex(j.at("constraint_violation").get<std::string>(), f + ".constraint_violation");
  s.kkt_residual = DoubleFromHex(j.at("kkt_residual").get<std::string>(), f + ".kkt_residual");
  s.reduced_gradient =
      DoubleFromHex(j.at("reduced_gradient").get<std::string>(), f + ".reduced_gradient");
  s.solution.q = VectorsFromHex(j.at("q"), f + ".q");
  s.solution.u = VectorsFromHex(j.at("u"), f + ".u");
  return s;
}

}  // namespace

json ToJson(const SolvedStart& s) {
  const StartOutcome& o = s.outcome;
  return {{"index", s.index},
          {"name", o.name},
          {"status", std::string(solvers::ToString(o.status))},
          {"converged", o.converged},
          {"cost", HexDouble(o.cost)},
          {"start_cost", HexDouble(o.start_cost)},
          {"iterations", o.iterations},
          {"solve_time_s", HexDouble(o.solve_time_s)},
          {"failure", o.failure},
          {"summary", SummaryJson(s.summary)}};
}

SolvedStart SolvedStartFromJson(const json& j) {
  const std::string f = "start " + (j.contains("index") ? j["index"].dump() : std::string("?"));
  return Reading(f, [&] {
    SolvedStart s;
    s.index = j.at("index").get<int>();
    StartOutcome& o = s.outcome;
    o.name = j.at("name").get<std::string>();
    o.status = solvers::SolverStatusFromString(j.at("status").get<std::string>());
    o.converged = j.at("converged").get<bool>();
    o.cost = DoubleFromHex(j.at("cost").get<std::string>(), f + ".cost");
    o.start_cost = DoubleFromHex(j.at("start_cost").get<std::string>(), f + ".start_cost");
    o.iterations = j.at("iterations").get<int>();
    o.solve_time_s = DoubleFromHex(j.at("solve_time_s").get<std::string>(), f + ".solve_time_s");
    o.failure = j.at("failure").get<std::string>();
    o.optimum = -1;
    s.summary = SummaryFromJson(j.at("summary"), f + ".summary");
    return s;
  });
}

namespace {

// Writes or reads each field by name, so that each options struct lists its fields once for
// both directions.
struct JsonWriter {
  json* j;
  template <class T>
  void operator()(const char* key, const T& v) {
    (*j)[key] = v;
  }
};
struct JsonReader {
  const json* j;
  std::string prefix;
  template <class T>
  void operator()(const char* key, T& v) {
    Reading(prefix + key, [&] { return v = j->at(key).get<T>(); });
  }
};

template <class O, class A>
void VisitIpopt(O& o, A& a) {
  a("tol", o.tol);
  a("acceptable_tol", o.acceptable_tol);
  a("constr_viol_tol", o.constr_viol_tol);
  a("max_iter", o.max_iter);
  a("max_cpu_time_s", o.max_cpu_time_s);
  a("hessian_approximation", o.hessian_approximation);
  a("linear_solver", o.linear_solver);
  a("mumps_pivot_order", o.mumps_pivot_order);
  a("mu_strategy", o.mu_strategy);
  a("print_level", o.print_level);
  a("capture_log", o.capture_log);
  a("warm_start", o.warm_start);
  a("derivative_test", o.derivative_test);
  a("derivative_test_tol", o.derivative_test_tol);
  a("string_options", o.string_options);
  a("numeric_options", o.numeric_options);
  a("integer_options", o.integer_options);
}

template <class O, class A>
void VisitRiccati(O& o, A& a) {
  a("tol", o.tol);
  a("complementarity_tol", o.complementarity_tol);
  a("max_iterations", o.max_iterations);
  a("max_time_s", o.max_time_s);
  a("mu_init", o.mu_init);
  a("warm_start_mu_init", o.warm_start_mu_init);
  a("mu_linear_decrease", o.mu_linear_decrease);
  a("mu_superlinear_power", o.mu_superlinear_power);
  a("barrier_tol_factor", o.barrier_tol_factor);
  a("bound_push", o.bound_push);
  a("warm_start_bound_push", o.warm_start_bound_push);
  a("min_step", o.min_step);
  a("unconstrained_first", o.unconstrained_first);
  a("unconstrained_first_iterations", o.unconstrained_first_iterations);
  a("capture_log", o.capture_log);
}

// The multi-start's options that determine the result (threads does not).
template <class O, class A>
void VisitMultiStart(O& o, A& a) {
  a("perturbed_starts", o.perturbed_starts);
  a("seed", o.seed);
  a("perturbation_fraction", o.perturbation_fraction);
  a("continuation", o.continuation);
  a("cluster_cost_rel_tol", o.cluster_cost_rel_tol);
  a("cluster_q_tol_rad", o.cluster_q_tol_rad);
}

template <class O, class A>
void VisitGap(O& o, A& a) {
  a("horizon_s", o.horizon_s);
  a("controllers", o.controllers);
  a("enforce_position_limits", o.enforce_position_limits);
  a("cross_check_ipopt", o.cross_check_ipopt);
  a("cross_check_nlopt", o.cross_check_nlopt);
  a("deadline_radius_m", o.deadline_radius_m);
}

// An optional as null or its value.
template <class T>
json OptionalJson(const std::optional<T>& v) {
  return v ? json(*v) : json();
}
template <class T>
std::optional<T> OptionalFromJson(const json& j, const std::string& key) {
  return Reading(key, [&]() -> std::optional<T> {
    const json& v = j.at(key);
    if (v.is_null()) return std::nullopt;
    return v.get<T>();
  });
}

}  // namespace

json ToJson(const GapOptions& o) {
  json j, ms, ipopt, riccati;
  JsonWriter w{&j}, wm{&ms}, wi{&ipopt}, wr{&riccati};
  VisitGap(o, w);
  VisitMultiStart(o.multi_start, wm);
  VisitIpopt(o.ipopt, wi);
  VisitRiccati(o.riccati, wr);
  j["enforce_speed_limits"] = OptionalJson(o.enforce_speed_limits);
  j["seed"] = OptionalJson(o.seed);
  j["deadline_s"] = OptionalJson(o.deadline_s);
  j["initial_guess"] = std::string(ToString(o.initial_guess));
  j["backend"] = std::string(solvers::ToString(o.backend));
  j["multi_start"] = ms;
  j["ipopt"] = ipopt;
  j["riccati"] = riccati;
  return j;
}

GapOptions GapOptionsFromJson(const json& j) {
  GapOptions o;
  JsonReader r{&j, ""};
  VisitGap(o, r);
  o.enforce_speed_limits = OptionalFromJson<bool>(j, "enforce_speed_limits");
  o.seed = OptionalFromJson<std::uint64_t>(j, "seed");
  o.deadline_s = OptionalFromJson<double>(j, "deadline_s");
  o.initial_guess = GapInitialGuessFromString(
      Reading("initial_guess", [&] { return j.at("initial_guess").get<std::string>(); }));
  o.backend = solvers::BackendFromString(
      Reading("backend", [&] { return j.at("backend").get<std::string>(); }));
  const auto section = [&](const char* key) -> const json& {
    return Reading(key, [&]() -> const json& { return j.at(key); });
  };
  JsonReader rm{&section("multi_start"), "multi_start."};
  JsonReader ri{&section("ipopt"), "ipopt."};
  JsonReader rr{&section("riccati"), "riccati."};
  VisitMultiStart(o.multi_start, rm);
  VisitIpopt(o.ipopt, ri);
  VisitRiccati(o.riccati, rr);
  return o;
}

}  // namespace lyapac::verify
