// lyapac certify / certify --check / certify-merge: the certificate of the verified controller.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "certify/certify.h"
#include "certify/certify_check.h"
#include "cli/commands.h"
#include "cli/expectations.h"
#include "reports/certificate_report.h"
#include "reports/provenance.h"
#include "scenarios/scenario.h"

namespace lyapac::cli {

namespace {

struct CertifyArgs {
  std::string scenario, out, check, shard = "0/1";
  std::vector<std::string> overrides;
  int threads = 1, max_depth = 40, base_depth = 10;
  long long max_boxes = 2'000'000;
  long long volume_samples = 20000;
  double seed_margin = 0.0;      // --seed-margin [rad]
  ExpectationArgs expectations;  ///< --expect, --junit
};

void PrintCertificate(const lyapunov::Certificate& c, const std::string& out,
                      const std::vector<std::string>& run_reasons) {
  std::printf("lyapac certify: %s (%s)\n", c.holds ? "HOLDS" : "DOES NOT HOLD", out.c_str());
  std::printf(
      "  P1 joint boxes: %lld explored, %lld proved, %lld excluded, %lld undecided "
      "(the region: the proved leaves)\n",
      c.joint_counts.explored, c.joint_counts.proved, c.joint_counts.excluded,
      c.joint_counts.undecided);
  if (c.filter.barrier) {
    std::printf(
        "  barrier h >= h_min = %.6g: %lld leaves below it (h < h_min proved); every q of the box "
        "with h >= h_min in the region: %s\n",
        c.filter.barrier_h_min, c.joint_counts.below_barrier,
        c.barrier_region_complete ? "yes" : "NO");
  }
  std::printf("  P2/P3 y leaves: %lld explored, %lld proved, %lld undecided, %lld failed\n",
              c.error_counts.explored, c.error_counts.proved, c.error_counts.undecided,
              c.error_counts.failed);
  std::printf("  wall time %.3f s (%.0f boxes/s)\n", c.wall_time_s,
              c.wall_time_s > 0 ? c.joint_counts.explored / c.wall_time_s : 0.0);
  for (std::size_t i = 0; i < c.runs.size(); ++i) {
    const lyapunov::RunCoverage& r = c.runs[i];
    std::printf(
        "  run %s: %s; enters at t = %.3f s, %lld uncovered steps after (%lld in region, "
        "%lld in ball, %lld uncovered of %zu)\n",
        r.controller.c_str(), r.covered ? "covered" : "NOT covered", r.entry_s,
        r.uncovered_steps_after, r.steps_in_region, r.steps_in_ball, r.steps_uncovered,
        r.step_status.size());
    if (i < run_reasons.size() && !run_reasons[i].empty()) {
      std::printf("    %s\n", run_reasons[i].c_str());
    }
  }
  if (c.volume.samples > 0) {
    const lyapunov::RegionVolume& v = c.volume;
    std::printf(
        "  region volume (sampled, %lld q from the joint box): %.2f %% of the box's regular part "
        "(sigma_min >= s, %lld samples; 95 %% %.2f-%.2f %%) is in the region, %.2f %% of the "
        "box\n",
        v.samples, 100.0 * v.fraction, v.regular, 100.0 * v.fraction_lo, 100.0 * v.fraction_hi,
        100.0 * static_cast<double>(v.proved) / static_cast<double>(v.samples));
  }
  if (c.rate.computed) {
    const std::string measured =
        std::isnan(c.rate.measured_s) ? "never" : std::to_string(c.rate.measured_s) + " s";
    if (c.rate.holds) {
      std::printf(
          "  certified rate: from the start (||e|| = %.4g m), ||e|| <= %g m after at most "
          "%lld steps, t_cert = %.3f s; the offline run itself: %s\n",
          c.rate.from_error_m, c.rate.target_m, c.rate.steps, c.rate.t_cert_s, measured.c_str());
    } else {
      std::printf("  certified rate: none (%s); the offline run: %s\n", c.rate.why_not.c_str(),
                  measured.c_str());
    }
  }
  if (c.first_failure.present) {
    std::printf("  first failure: %s leaf '%s': %s\n  %s\n", c.first_failure.obligation.c_str(),
                c.first_failure.path.c_str(), c.first_failure.message.c_str(),
                c.first_failure.numbers.dump().c_str());
  }
}

void RunCheck(const std::string& file) {
  const lyapunov::Certificate c = reports::ReadCertificate(file);
  const certify::CheckSummary s = certify::CheckCertificate(c);
  std::cout << s.FullReport();
  if (!s.passed) throw ExitStatus{1};
}

// With --expect or --junit, the certificate's verdicts decide the exit status; without, it is 1
// when the certificate does not hold.
void FinishCertificate(const lyapunov::Certificate& c, const std::vector<Expectation>& expect,
                       const ExpectationArgs& args, const std::string& source,
                       const std::string& out, const StageTimer& timer) {
  if (args.any()) {
    FinishExpectations(JudgeExpectations("lyapac certify", source, verify::CertificateVerdicts(c),
                                         expect, out, timer.seconds()),
                       args.junit);
    return;
  }
  if (!c.holds) throw ExitStatus{1};
}

void RunCertify(const CertifyArgs& a) {
  const StageTimer timer;  // the stage's wall time, JUnit's `time`
  if (a.scenario.empty()) throw UsageError("certify: expected a SCENARIO file (or --check FILE)");
  if (a.out.empty()) throw UsageError("certify: --out DIR is required");
  const std::vector<Expectation> expect =
      ParseExpectations(a.expectations.expect, verify::ClaimSource::kCertify);
  CheckJunitPath(a.expectations.junit);
  certify::CertifyOptions o;
  o.joints.threads = a.threads;
  o.joints.max_depth = a.max_depth;
  o.joints.max_boxes = a.max_boxes;
  o.volume_samples = a.volume_samples;
  o.seed_margin_rad = a.seed_margin;
  o.joints.base_depth = a.base_depth;
  ParseShard(a.shard, &o.joints.shard_index, &o.joints.shard_count);
  if (o.joints.shard_count > 1 && a.expectations.any()) {
    throw UsageError("--expect/--junit: a shard (--shard " + a.shard +
                     ") proves only its subtrees; give them to certify-merge");
  }
  o.git_revision = reports::GitRevision();
  std::string why;
  if (!o.IsValid(&why)) throw std::invalid_argument(why);
  const scenarios::Scenario sc = scenarios::LoadScenario(a.scenario, a.overrides);
  o.volume_seed = sc.seed;  // the scenario's seed fixes every draw
  const certify::CertifyProblem p = certify::ProblemOf(sc, sc.certificate);
  const lyapunov::Certificate c = certify::Certify(p, o);
  const std::vector<std::string> reasons = reports::UncoveredRunReasons(c, p.run);
  reports::WriteCertificateDirectory(a.out, c, reasons);
  PrintCertificate(c, a.out, reasons);
  FinishCertificate(c, expect, a.expectations, a.scenario, a.out, timer);
}

void AddCertify(CLI::App& app) {
  auto a = std::make_shared<CertifyArgs>();
  CLI::App* c = app.add_subcommand(
      "certify", "Prove (interval arithmetic) that the ac-certified filter decreases the true V");
  c->add_option("scenario", a->scenario, "Scenario YAML file (with a certificate: section)");
  c->add_option("--out", a->out, "Directory for certificate.json and certificate.md");
  c->add_option("--check", a->check,
                "Re-check a certificate.json with MPFI (exit 0 iff it passes)");
  c->add_option("--set", a->overrides, "key.path=value scenario override (repeatable)")
      ->allow_extra_args(false);
  AddWeightsOption(c, &a->overrides);
  c->add_option("--threads", a->threads, "Worker threads (results do not depend on it)");
  c->add_option("--shard", a->shard, "Search shard i of M (i/M); merge with certify-merge");
  c->add_option("--max-boxes", a->max_boxes, "P1 box budget (split evenly over 64 subtrees)");
  c->add_option("--max-depth", a->max_depth, "P1 deepest bisection (≤ 62)");
  c->add_option("--volume-samples", a->volume_samples,
                "q sampled from the joint box (the scenario's seed) for the region's share of "
                "its regular volume (0: none)");
  c->add_option(
      "--seed-margin", a->seed_margin,
      "P1 refinement also around each run state q: the seeds q ± m e_j [rad] (0: the run "
      "states alone), so a live run a little off the offline one stays in refined leaves");
  c->add_option("--base-depth", a->base_depth,
                "P1 uniform depth; deeper, only boxes holding a run state with ‖e‖ ≥ ρ_b are "
                "bisected (-1: all)");
  AddExpectationOptions(c, &a->expectations);
  c->callback([a] {
    if (!a->check.empty()) {
      if (!a->scenario.empty()) throw UsageError("certify: --check FILE takes no SCENARIO");
      if (a->expectations.any()) {
        throw UsageError(
            "certify: --check FILE takes no --expect/--junit (its exit status is "
            "the re-check's)");
      }
      RunCheck(a->check);
      return;
    }
    RunCertify(*a);
  });
}

void AddCertifyMerge(CLI::App& app) {
  auto dirs = std::make_shared<std::vector<std::string>>();
  auto out = std::make_shared<std::string>();
  auto exp = std::make_shared<ExpectationArgs>();
  CLI::App* m =
      app.add_subcommand("certify-merge", "Merge certify shards into the unsharded certificate");
  m->add_option("dirs", *dirs, "Shard directories (or their certificate.json)")->required();
  m->add_option("--out", *out, "Merged directory")->required();
  AddExpectationOptions(m, exp.get());
  m->callback([dirs, out, exp] {
    const StageTimer timer;
    const std::vector<Expectation> expect =
        ParseExpectations(exp->expect, verify::ClaimSource::kCertify);
    CheckJunitPath(exp->junit);
    std::vector<lyapunov::Certificate> shards;
    for (const std::string& d : *dirs) shards.push_back(reports::ReadCertificate(d));
    const lyapunov::Certificate c = certify::MergeCertificates(shards);
    const std::vector<std::string> reasons = reports::UncoveredRunReasons(c, {});
    reports::WriteCertificateDirectory(*out, c, reasons);
    PrintCertificate(c, *out, reasons);
    FinishCertificate(c, expect, *exp, *out, *out, timer);
  });
}

}  // namespace

void RegisterCertifyCommands(CLI::App& app) {
  AddCertify(app);
  AddCertifyMerge(app);
}

}  // namespace lyapac::cli
