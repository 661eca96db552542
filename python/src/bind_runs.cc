// The CLI's verbs from Python: lyapac.gap, verify, certify and check_certificate, each returning
// what its JSON file holds as a dict, built from the same library calls as cli/cmd_*.cc.
#include <pybind11/functional.h>
#include <pybind11/stl.h>

#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "certify/certify.h"
#include "certify/certify_check.h"
#include "cli/expectations.h"
#include "controller/certified.h"
#include "lyapunov/certificate.h"
#include "python/src/bindings.h"
#include "reports/certificate_report.h"
#include "reports/gap_report.h"
#include "reports/provenance.h"
#include "reports/run_directory.h"
#include "reports/verify_report.h"
#include "reports/verify_run.h"
#include "reports/weights_report.h"
#include "scenarios/scenario.h"
#include "verify/checks.h"
#include "verify/claims.h"
#include "verify/optimality_gap.h"
#include "verify/train.h"

namespace lyapac::python {

namespace {

using scenarios::Scenario;

py::dict ExpectationsDict(const cli::ExpectationReport& r) {
  py::list cases;
  for (const cli::ExpectationCase& c : r.cases) {
    py::dict d;
    d["id"] = c.id;
    d["claim"] = c.claim;
    d["has_verdict"] = c.has_verdict;
    d["verdict"] = c.has_verdict ? JsonToPython(verify::ToJson(c.verdict)) : py::object(py::none());
    d["expected"] = c.expected;
    d["expected_status"] =
        c.expected ? py::object(py::str(std::string(verify::ToString(c.expected_status))))
                   : py::object(py::none());
    d["met"] = c.met;
    d["message"] = c.message;
    cases.append(d);
  }
  py::dict d;
  d["suite"] = r.suite;
  d["expectations"] = r.expectations;
  d["unmet"] = r.unmet;
  d["all_met"] = r.all_met();
  d["wall_time_s"] = r.wall_time_s;
  d["cases"] = cases;
  d["console"] = cli::ExpectationConsoleReport(r);
  return d;
}

// {"bound_21": "fails"} as the CLI's --expect values, parsed by the CLI's parser.
std::vector<cli::Expectation> ExpectationsArg(
    const std::optional<std::map<std::string, std::string>>& e, verify::ClaimSource source) {
  std::vector<std::string> values;
  if (e) {
    for (const auto& [claim, status] : *e) values.push_back(claim + "=" + status);
  }
  return cli::ParseExpectations(values, source);
}

std::vector<std::string> OverridesOf(const py::object& scenario) {
  if (!py::hasattr(scenario, "overrides")) return {};
  return scenario.attr("overrides").cast<std::vector<std::string>>();
}

verify::GapOptions GapOptionsOf(double horizon_s, std::optional<std::vector<std::string>> ctls,
                                const std::string& backend, const std::string& initial_guess,
                                std::optional<int> starts, std::optional<std::uint64_t> seed,
                                int threads, std::optional<bool> speed_limits, bool position_limits,
                                bool ipopt_check, bool nlopt_check,
                                std::optional<double> deadline_s, double deadline_radius_m) {
  verify::GapOptions o;
  o.horizon_s = horizon_s;
  if (ctls) o.controllers = *ctls;
  o.initial_guess = verify::GapInitialGuessFromString(initial_guess);
  if (starts) o.multi_start.perturbed_starts = *starts;
  if (seed) o.seed = *seed;
  o.multi_start.threads = threads;
  o.enforce_speed_limits = speed_limits;
  o.enforce_position_limits = position_limits;
  o.backend = solvers::BackendFromString(backend);
  o.cross_check_ipopt = ipopt_check;
  o.cross_check_nlopt = nlopt_check;
  o.deadline_s = deadline_s;
  o.deadline_radius_m = deadline_radius_m;
  std::string why;
  if (!o.IsValid(&why) || !o.multi_start.IsValid(&why)) throw std::invalid_argument(why);
  return o;
}

py::dict Gap(const Scenario& s, double horizon_s, std::optional<std::vector<std::string>> ctls,
             const std::string& backend, const std::string& initial_guess,
             std::optional<int> starts, std::optional<std::uint64_t> seed, int threads,
             std::optional<bool> speed_limits, bool position_limits, bool ipopt_check,
             bool nlopt_check, std::optional<std::string> out,
             std::optional<double> expect_gap_below, std::optional<std::string> junit,
             std::optional<double> deadline_s, double deadline_radius_m) {
  const verify::GapOptions o = GapOptionsOf(
      horizon_s, std::move(ctls), backend, initial_guess, starts, seed, threads, speed_limits,
      position_limits, ipopt_check, nlopt_check, deadline_s, deadline_radius_m);
  if (expect_gap_below) cli::CheckGapThreshold(*expect_gap_below);
  if (junit && !expect_gap_below) throw std::invalid_argument("junit: expected expect_gap_below");
  if (junit) cli::CheckJunitPath(*junit);
  std::optional<verify::GapResult> r;
  std::vector<std::string> plots;
  double wall_time_s = 0.0;
  {
    py::gil_scoped_release release;
    const cli::StageTimer timer;
    r = reports::ComputeScenarioGap(s, o);
    wall_time_s = timer.seconds();
    if (out) plots = reports::WriteGapReport(*r, s, *out);
  }
  nlohmann::json j = reports::GapJson(*r);
  if (out) j["plots"] = plots;
  py::dict d = JsonToPython(j);
  if (expect_gap_below) {
    const cli::ExpectationReport rep =
        cli::GapExpectationReport(*r, *expect_gap_below, wall_time_s);
    if (junit) cli::WriteJunitFile(*junit, rep);
    d["expectations"] = ExpectationsDict(rep);
  }
  return d;
}

using VerifySetter = std::function<void(verify::VerifyRunConfig*, py::handle)>;

template <typename T>
T Cast(py::handle v, const std::string& key) {
  try {
    return v.cast<T>();
  } catch (const py::cast_error&) {
    throw std::invalid_argument(key + ": expected a " + py::type_id<T>() + ", got " +
                                std::string(py::repr(v)));
  }
}

// verify's options by name (the CLI's flags, with _ for -): what each sets in the config.
const std::map<std::string, VerifySetter>& VerifySetters() {
  using C = verify::VerifyRunConfig;
  static const std::map<std::string, VerifySetter> kSetters = {
      {"samples", [](C* c, py::handle v) { c->samples = Cast<std::int64_t>(v, "samples"); }},
      {"seed", [](C* c, py::handle v) { c->SetSeed(Cast<std::uint64_t>(v, "seed")); }},
      {"samplers",
       [](C* c, py::handle v) {
         c->samplers.clear();
         for (const std::string& s : Cast<std::vector<std::string>>(v, "samplers")) {
           c->samplers.push_back(verify::SamplerKindFromString(s));
         }
       }},
      {"error_radius_m",
       [](C* c, py::handle v) { c->sampling.error_radius_m = Cast<double>(v, "error_radius_m"); }},
      {"weight_half_width",
       [](C* c, py::handle v) {
         c->sampling.weight_half_width = Cast<double>(v, "weight_half_width");
       }},
      {"cost_to_go",
       [](C* c, py::handle v) {
         c->lyapunov.cost_to_go = lyapunov::CostToGoFromString(Cast<std::string>(v, "cost_to_go"));
       }},
      {"horizon_steps",
       [](C* c, py::handle v) { c->lyapunov.horizon_steps = Cast<int>(v, "horizon_steps"); }},
      {"ground_truth_tol",
       [](C* c, py::handle v) {
         c->lyapunov.ground_truth_tol = Cast<double>(v, "ground_truth_tol");
       }},
      {"ground_truth_spot_checks",
       [](C* c, py::handle v) {
         c->lyapunov.ground_truth_spot_check_fraction = Cast<double>(v, "ground_truth_spot_checks");
       }},
      {"ground_truth_starts",
       [](C* c, py::handle v) {
         c->lyapunov.ground_truth_starts = Cast<int>(v, "ground_truth_starts");
       }},
      {"trajectory_stride",
       [](C* c, py::handle v) {
         c->trajectory_ground_truth_stride = Cast<int>(v, "trajectory_stride");
       }},
      {"falsify_starts",
       [](C* c, py::handle v) { c->falsify.starts = Cast<int>(v, "falsify_starts"); }},
      {"falsify_local_evals",
       [](C* c, py::handle v) {
         c->falsify.local_max_evaluations = Cast<int>(v, "falsify_local_evals");
       }},
      {"falsify_global_evals",
       [](C* c, py::handle v) {
         c->falsify.global_max_evaluations = Cast<int>(v, "falsify_global_evals");
       }},
      {"gamma", [](C* c, py::handle v) { c->constants.gamma = Cast<double>(v, "gamma"); }},
      {"gamma_factor",
       [](C* c, py::handle v) { c->constants.gamma_factor = Cast<double>(v, "gamma_factor"); }},
      {"jacobian_samples",
       [](C* c, py::handle v) {
         c->constants.jacobian_samples = Cast<int>(v, "jacobian_samples");
       }},
      {"trajectory_duration_s",
       [](C* c, py::handle v) {
         c->trajectory_duration_s = Cast<double>(v, "trajectory_duration_s");
       }},
      {"discretization_states",
       [](C* c, py::handle v) {
         c->discretization_states = Cast<int>(v, "discretization_states");
       }},
  };
  return kSetters;
}

// The stages not to run, by name (verify/checks.h); an unknown name is refused naming the known.
void ApplySkip(const std::vector<std::string>& skip, verify::VerifyRunConfig* cfg) {
  for (const std::string& name : skip) {
    std::string known;
    bool found = false;
    for (const verify::CheckStage& stage : verify::CheckStages()) {
      known += (known.empty() ? "" : ", ") + std::string(stage.name);
      found = found || stage.name == name;
    }
    if (!found) {
      throw std::invalid_argument("skip: expected stage names among " + known + ", got '" + name +
                                  "'");
    }
    cfg->skipped_stages.insert(name);
  }
}

verify::VerifyRunConfig VerifyConfigOf(const py::object& scenario, const py::kwargs& options) {
  verify::VerifyRunConfig cfg;
  cfg.scenario_path = scenario.cast<const Scenario&>().source_path;
  cfg.overrides = OverridesOf(scenario);
  cfg.SetSeed(cfg.seed);
  std::optional<double> phi, eps;
  for (auto [k, v] : options) {
    const std::string key = py::str(k);
    if (key == "phi_cM" || key == "eps_cM") {
      (key == "phi_cM" ? phi : eps) = Cast<double>(v, key);
      continue;
    }
    if (key == "skip") {
      ApplySkip(Cast<std::vector<std::string>>(v, "skip"), &cfg);
      continue;
    }
    const auto it = VerifySetters().find(key);
    if (it == VerifySetters().end()) throw std::invalid_argument(key + ": unknown verify option");
    it->second(&cfg, v);
  }
  if (phi.has_value() != eps.has_value()) {
    throw std::invalid_argument("phi_cM/eps_cM: expected both, got one");
  }
  if (phi) {
    cfg.constants.critic_bound_method = verify::CriticBoundMethod::kGiven;
    cfg.constants.phi_cM = *phi;
    cfg.constants.eps_cM = *eps;
  }
  cfg.Validate();
  return cfg;
}

py::dict Verify(const py::object& scenario, int threads,
                std::optional<std::map<std::string, std::string>> expect,
                std::optional<std::string> out, std::optional<std::string> junit,
                const py::kwargs& options) {
  const Scenario& sc = scenario.cast<const Scenario&>();
  verify::VerifyRunConfig cfg = VerifyConfigOf(scenario, options);
  const std::vector<cli::Expectation> expectations =
      ExpectationsArg(expect, verify::ClaimSource::kVerify);
  if (junit) cli::CheckJunitPath(*junit);
  reports::SetScenarioSubject(sc, &cfg);
  const reports::ShardInfo shard{0, 1};
  verify::VerifyOutcome o;
  double wall_time_s = 0.0;
  {
    py::gil_scoped_release release;
    const cli::StageTimer timer;
    o = reports::RunVerifySweep(sc, cfg, threads, shard, /*show_progress=*/false);
    if (out) {
      reports::FinishVerifyRun(*out, sc, cfg, &o, shard, reports::SweepTiming(o, threads, "0/1"));
    } else {
      verify::Postprocess(sc, cfg, &o);
    }
    wall_time_s = timer.seconds();
  }
  py::dict d = JsonToPython(reports::VerifyJson(sc, cfg, o, shard));
  if (expect || junit) {
    const cli::ExpectationReport rep =
        cli::JudgeExpectations("lyapac verify", cfg.scenario_path, o.verdicts, expectations,
                               out.value_or(""), wall_time_s);
    if (junit) cli::WriteJunitFile(*junit, rep);
    d["expectations"] = ExpectationsDict(rep);
  }
  return d;
}

certify::CertifyOptions CertifyOptionsOf(int threads, int max_depth, int base_depth,
                                         long long max_boxes, long long volume_samples,
                                         double seed_margin_rad) {
  certify::CertifyOptions o;
  o.joints.threads = threads;
  o.joints.max_depth = max_depth;
  o.joints.base_depth = base_depth;
  o.joints.max_boxes = max_boxes;
  o.volume_samples = volume_samples;
  o.seed_margin_rad = seed_margin_rad;
  o.git_revision = reports::GitRevision();
  std::string why;
  if (!o.IsValid(&why)) throw std::invalid_argument(why);
  return o;
}

py::dict Certify(const py::object& scenario, int threads, int max_depth, int base_depth,
                 long long max_boxes, long long volume_samples, double seed_margin_rad,
                 std::optional<std::map<std::string, std::string>> expect,
                 std::optional<std::string> out, std::optional<std::string> junit) {
  const Scenario& sc = scenario.cast<const Scenario&>();
  certify::CertifyOptions o =
      CertifyOptionsOf(threads, max_depth, base_depth, max_boxes, volume_samples, seed_margin_rad);
  o.volume_seed = sc.seed;  // the scenario's seed fixes every draw, as in `lyapac certify`
  const std::vector<cli::Expectation> expectations =
      ExpectationsArg(expect, verify::ClaimSource::kCertify);
  if (junit) cli::CheckJunitPath(*junit);
  std::optional<lyapunov::Certificate> c;
  std::vector<std::string> reasons;
  double wall_time_s = 0.0;
  {
    py::gil_scoped_release release;
    const cli::StageTimer timer;
    const certify::CertifyProblem p = certify::ProblemOf(sc, sc.certificate);
    c = certify::Certify(p, o);
    reasons = reports::UncoveredRunReasons(*c, p.run);
    if (out) reports::WriteCertificateDirectory(*out, *c, reasons);
    wall_time_s = timer.seconds();
  }
  py::dict d = JsonToPython(lyapunov::ToJson(*c));
  d["run_reasons"] = reasons;
  if (expect || junit) {
    const cli::ExpectationReport rep =
        cli::JudgeExpectations("lyapac certify", sc.source_path, verify::CertificateVerdicts(*c),
                               expectations, out.value_or(""), wall_time_s);
    if (junit) cli::WriteJunitFile(*junit, rep);
    d["expectations"] = ExpectationsDict(rep);
  }
  return d;
}

py::dict CheckSummaryDict(const certify::CheckSummary& s) {
  py::dict d;
  d["passed"] = s.passed;
  d["joint_leaves_checked"] = s.joint_leaves_checked;
  d["error_leaves_checked"] = s.error_leaves_checked;
  d["joint_boxes_evaluated"] = s.joint_boxes_evaluated;
  d["error_pieces_evaluated"] = s.error_pieces_evaluated;
  d["curvature_bound_m"] = s.curvature_bound_m;
  d["jacobian_bound"] = s.jacobian_bound;
  d["failures_total"] = s.failures_total;
  py::list failures;
  for (const certify::CheckFailure& f : s.failures) {
    failures.append(py::dict(py::arg("obligation") = f.obligation, py::arg("path") = f.path,
                             py::arg("message") = f.message));
  }
  d["failures"] = failures;
  d["notes"] = s.notes;
  d["wall_time_s"] = s.wall_time_s;
  d["report"] = s.FullReport();
  return d;
}

// A certificate dict (certify's result, or certificate.json read by the user) or a path.
py::dict CheckCertificate(const py::object& certificate) {
  lyapunov::Certificate c;
  if (py::isinstance<py::str>(certificate)) {
    c = reports::ReadCertificate(certificate.cast<std::string>());
  } else {
    py::dict d = certificate.attr("copy")();
    for (const char* key : {"run_reasons", "expectations"}) {
      if (d.contains(key)) PyDict_DelItemString(d.ptr(), key);
    }
    c = lyapunov::CertificateFromJson(PythonToJson(d, "certificate"));
  }
  certify::CheckSummary s;
  {
    py::gil_scoped_release release;
    s = certify::CheckCertificate(c);
  }
  return CheckSummaryDict(s);
}

void RegisterGap(py::module_& m) {
  m.def("gap", &Gap, py::arg("scenario"), py::arg("horizon_s") = 1.0,
        py::arg("controllers") = py::none(), py::arg("backend") = "riccati",
        py::arg("initial_guess") = "multi-start", py::arg("starts") = py::none(),
        py::arg("seed") = py::none(), py::arg("threads") = 0, py::arg("speed_limits") = py::none(),
        py::arg("position_limits") = true, py::arg("ipopt_check") = true,
        py::arg("nlopt_check") = false, py::arg("out") = py::none(),
        py::arg("expect_gap_below") = py::none(), py::arg("junit") = py::none(),
        py::arg("deadline_s") = py::none(),
        py::arg("deadline_radius_m") = verify::GapOptions{}.deadline_radius_m,
        "`lyapac gap`: each controller's optimality gap against the best known optimum of the "
        "multi-start (verify/multi_start.h). Returns what gap.json holds (optimal_cost, "
        "ground_truth, controllers.<name>.relative_gap, ...); with out, writes the run "
        "directory; with expect_gap_below X, adds 'expectations' (cases gap_below:<controller>) "
        "and, with junit, writes the JUnit file. controllers default to the scenario's list; "
        "threads 0: the hardware's (the result does not depend on it). The GIL is released.");
}

// `lyapac train`: the weights' JSON as a dict (written to out when given).
py::dict Train(const Scenario& given, std::optional<std::uint64_t> seed, int threads,
               double horizon_s, double data_end_s, double label_horizon_s, double perturbation_rad,
               int perturbation_every, int perturbations, int label_steps, double ridge,
               double gate_low_m, double gate_high_m, std::optional<std::string> out) {
  verify::TrainOptions o;
  o.seed = seed;
  o.threads = threads;
  o.horizon_s = horizon_s;
  o.data_end_s = data_end_s;
  o.label_horizon_s = label_horizon_s;
  o.perturbation_rad = perturbation_rad;
  o.perturbation_every_steps = perturbation_every;
  o.perturbations_per_state = perturbations;
  o.label_steps = label_steps;
  o.ridge = ridge;
  o.gate_low_m = gate_low_m;
  o.gate_high_m = gate_high_m;
  std::string why;
  if (!o.IsValid(&why)) throw std::invalid_argument(why);
  // Trained from the prior, never on top of weights the scenario loads (as `lyapac train`).
  Scenario s = given;
  auto& co = s.options.Mutable<controller::CertifiedOptions>();
  co.weights.clear();
  co.correction.reset();
  std::string text;
  {
    py::gil_scoped_release release;
    verify::TrainResult r = verify::TrainCorrection(s.run(), o);
    text = reports::TrainedWeightsText(s, o, &r);
    if (out) reports::WriteFileAtomic(*out, text);
  }
  return JsonToPython(nlohmann::json::parse(text));
}

void RegisterTrain(py::module_& m) {
  m.def("train", &Train, py::arg("scenario"), py::kw_only(), py::arg("seed") = py::none(),
        py::arg("threads") = 0, py::arg("horizon_s") = 20.0, py::arg("data_end_s") = 16.0,
        py::arg("label_horizon_s") = 8.0, py::arg("perturbation_rad") = 0.03,
        py::arg("perturbation_every") = 50, py::arg("perturbations") = 2,
        py::arg("label_steps") = 10, py::arg("ridge") = 1e-8, py::arg("gate_low_m") = 0.002,
        py::arg("gate_high_m") = 0.01, py::arg("out") = py::none(),
        "`lyapac train` (its defaults): ac-certified's correction fitted to (eq. 12) with the "
        "ground truth's co-state (verify/train.h). Returns what weights.json holds (A, gate_m, "
        "phase, provenance, training); with out, writes it. Load it with "
        "load_scenario(path, overrides=['ac_certified.weights=FILE']). seed: the scenario's "
        "when None. The GIL is released.");
}

void RegisterVerifyAndCertify(py::module_& m) {
  m.def("verify", &Verify, py::arg("scenario"), py::kw_only(), py::arg("threads") = 1,
        py::arg("expect") = py::none(), py::arg("out") = py::none(), py::arg("junit") = py::none(),
        "`lyapac verify`: design constants, the sampled sweep, the later stages and the verdicts. "
        "Returns what verify.json holds; expect={'bound_21': 'fails', ...} adds 'expectations' "
        "(judged as --expect). Options (library defaults when absent): samples, seed, samplers "
        "(['uniform', 'halton']), error_radius_m, weight_half_width, cost_to_go, horizon_steps, "
        "ground_truth_tol, ground_truth_spot_checks, ground_truth_starts, trajectory_stride, "
        "falsify_starts, falsify_local_evals, falsify_global_evals, gamma, gamma_factor, phi_cM "
        "and eps_cM, jacobian_samples, trajectory_duration_s, discretization_states, skip (stage "
        "names). Results depend on the seed only. The GIL is released.");
  m.def("certify", &Certify, py::arg("scenario"), py::kw_only(), py::arg("threads") = 1,
        py::arg("max_depth") = 40, py::arg("base_depth") = 10, py::arg("max_boxes") = 2'000'000,
        py::arg("volume_samples") = 20000, py::arg("seed_margin_rad") = 0.0,
        py::arg("expect") = py::none(), py::arg("out") = py::none(), py::arg("junit") = py::none(),
        "`lyapac certify` (its defaults): the interval-arithmetic certificate of the "
        "ac-certified filter over the scenario's certificate region. Returns what "
        "certificate.json holds plus 'run_reasons' (and 'expectations' with expect). The GIL "
        "is released.");
  m.def("check_certificate", &CheckCertificate, py::arg("certificate"),
        "`lyapac certify --check`: the independent MPFI re-check of a certificate (a dict as "
        "certify returns, or the path of certificate.json or its directory). Returns passed, "
        "counts, failures, notes and the report text.");
  m.def(
      "claim_ids",
      [](const std::string& source) {
        return verify::ClaimIds(
            common::ValueOf<verify::ClaimSource>(verify::kClaimSourceNames, source, "source"));
      },
      py::arg("source") = "verify", "The claim ids expect= accepts (verify, certify or gap).");
}

}  // namespace

void RegisterRuns(py::module_& m) {
  RegisterGap(m);
  RegisterTrain(m);
  RegisterVerifyAndCertify(m);
}

}  // namespace lyapac::python
