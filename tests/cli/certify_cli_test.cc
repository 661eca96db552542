// lyapac certify --check and certify-merge end to end (certificates made by the library on a
// small problem), exit statuses, and certify on paper-sim with the deliberately broken filters.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "reports/certificate_report.h"
#include "tests/certify/certify_test_util.h"

namespace {

namespace fs = std::filesystem;
using namespace lyapac;

struct Result {
  int status;
  std::string out;
};

Result RunCli(const std::string& args) {
  const std::string cmd = std::string(LYAPAC_CLI_PATH) + " " + args + " 2>&1";
  Result r{0, ""};
  FILE* p = popen(cmd.c_str(), "r");
  char buf[4096];
  while (size_t n = fread(buf, 1, sizeof buf, p)) r.out.append(buf, n);
  const int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

fs::path Tmp(const std::string& name) {
  const fs::path d =
      fs::temp_directory_path() / ("lyapac_certify_cli_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(d);
  return d;
}

std::string Slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// SmallProblem with a recorded run of 8 states: three inside the box, then q5 leaves it below
// (−1.05, −1.2, −1.1 rad against −1.0), then back inside.
certify::CertifyProblem ProblemWithAnExcursion() {
  certify::CertifyProblem p = certify::testing::SmallProblem();
  const double q5[] = {-0.9, -0.9, -0.9, -1.05, -1.2, -1.1, -0.9, -0.9};
  for (int k = 0; k < 8; ++k) {
    certify::RunState x;
    x.t = 0.002 * k;
    x.q << 0.0, -1.675, 1.1, 0.7, q5[k], 0.0;
    x.e_norm = 0.01;
    p.run.push_back(x);
  }
  return p;
}

TEST(CertifyCli, UncoveredRunReasonNamesTheJointTheBoundAndTheStep) {
  const certify::CertifyProblem p = ProblemWithAnExcursion();
  const lyapunov::Certificate c = certify::Certify(p, certify::testing::SmallOptions());
  ASSERT_TRUE(c.holds);
  ASSERT_EQ(c.runs.size(), 1u);
  ASSERT_EQ(c.runs[0].step_status, "rrr---rr");
  const std::string why = reports::UncoveredRunReason(c, c.runs[0], p.run);
  EXPECT_NE(why.find("its first uncovered step after the entry is step 3 (t = 0.006 s), q5 "
                     "(wrist_2) = -1.05 rad leaves the joint box [-1 rad, -0.8 rad] below its "
                     "lower bound -1 rad, and reaches -1.2 rad at step 4."),
            std::string::npos)
      << why;
  EXPECT_NE(why.find("`--expect runs_covered=holds` makes the exit status fail on it"),
            std::string::npos)
      << why;
  // Without the states (certify-merge) the step and its time only.
  EXPECT_NE(reports::UncoveredRunReason(c, c.runs[0], {}).find("step 3 (t = 0.006 s) (the run's"),
            std::string::npos);
  // certificate.md states it.
  const fs::path d = Tmp("excursion");
  reports::WriteCertificateDirectory(d, c, {why});
  EXPECT_NE(Slurp(d / "certificate.md").find(why), std::string::npos);
  fs::remove_all(d);
  // In the box but in a leaf not proved: its path and status.
  lyapunov::Certificate excluded = c;
  for (char& s : excluded.joint_leaves.status) s = 'x';
  lyapunov::RunCoverage r = c.runs[0];
  r.step_status = "--------";
  lyapunov::SummarizeRunCoverage(&r);
  const std::string leaf = reports::UncoveredRunReason(excluded, r, p.run);
  EXPECT_NE(leaf.find("it never enters the region; at its first step, step 0 (t = 0 s), q is in "
                      "the joint box but in the (P1) leaf `"),
            std::string::npos)
      << leaf;
  EXPECT_NE(leaf.find("which is not proved (excluded"), std::string::npos) << leaf;
  EXPECT_EQ(reports::UncoveredRunReason(c, lyapunov::RunCoverage{.covered = true}, {}), "");
}

TEST(CertifyCli, CheckPassesAGoodCertificateAndFailsATamperedOne) {
  const fs::path good = Tmp("good"), bad = Tmp("bad");
  lyapunov::Certificate c =
      certify::Certify(certify::testing::SmallProblem(), certify::testing::SmallOptions());
  reports::WriteCertificateDirectory(good, c);
  ASSERT_TRUE(fs::exists(good / "certificate.md"));
  EXPECT_NE(Slurp(good / "certificate.md").find("HOLDS"), std::string::npos);
  Result r = RunCli("certify --check " + (good / "certificate.json").string());
  EXPECT_EQ(r.status, 0) << r.out;
  c.region.sigma_min_m = 0.3;  // raised above what the box allows
  reports::WriteCertificateDirectory(bad, c);
  r = RunCli("certify --check " + (bad / "certificate.json").string());
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("P1"), std::string::npos) << r.out;
  r = RunCli("certify --check " + (bad / "missing.json").string());
  EXPECT_EQ(r.status, 2) << r.out;
  fs::remove_all(good);
  fs::remove_all(bad);
}

TEST(CertifyCli, MergeOfShardsEqualsTheWholeExceptWallTime) {
  auto o = certify::testing::SmallOptions();
  lyapunov::Certificate whole = certify::Certify(certify::testing::SmallProblem(), o);
  std::string dirs;
  for (int i = 0; i < 2; ++i) {
    o.joints.shard_index = i;
    o.joints.shard_count = 2;
    const fs::path d = Tmp("shard" + std::to_string(i));
    reports::WriteCertificateDirectory(d, certify::Certify(certify::testing::SmallProblem(), o));
    dirs += " " + d.string();
  }
  const fs::path merged = Tmp("merged");
  const Result r = RunCli("certify-merge" + dirs + " --out " + merged.string());
  ASSERT_EQ(r.status, 0) << r.out;
  lyapunov::Certificate m = reports::ReadCertificate(merged);
  m.wall_time_s = whole.wall_time_s = 0;
  EXPECT_EQ(lyapunov::ToJson(m), lyapunov::ToJson(whole));
  EXPECT_EQ(RunCli("certify --check " + merged.string() + "/certificate.json").status, 0);
  fs::remove_all(merged);
}

TEST(CertifyCli, BadInputExitsTwoAndWritesNothing) {
  const fs::path out = Tmp("bad_input");
  const std::string sim = std::string(LYAPAC_SOURCE_DIR) + "/scenarios/paper-sim.yaml";
  Result r = RunCli("certify " + sim + " --out " + out.string() + " --shard 3/2");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("--shard"), std::string::npos);
  r = RunCli("certify " + sim + " --out " + out.string() + " --max-depth 99");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_FALSE(fs::exists(out));
}

TEST(CertifyCli, PaperSimBrokenControllersDoNotHold) {
  // paper-sim's filter with a small joint box on its trajectory (σ_min ≥ 0.2 there), so the
  // first failure is the broken filter's, not (P1)'s.
  const std::string sim = std::string(LYAPAC_SOURCE_DIR) +
                          "/scenarios/paper-sim.yaml --set certificate.joint_box_rad=[[-3.2,3.2],"
                          "[-1.75,-1.6],[1.0,1.2],[0.6,0.8],[-1.0,-0.8],[-3.2,3.2]] "
                          "--set certificate.sigma_min_m=0.1 --set certificate.error_max_m=0.05";
  const fs::path out = Tmp("sim_noremainder");
  Result r = RunCli("certify " + sim + " --out " + out.string() +
                    " --set ac_certified.include_remainder=false --max-boxes 20000");
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("P3"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(out / "certificate.json"));
  const fs::path out2 = Tmp("sim_alpha");
  r = RunCli("certify " + sim + " --out " + out2.string() +
             " --set ac_certified.alpha=0.5 --max-boxes 20000");
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("P2"), std::string::npos) << r.out;
  fs::remove_all(out);
  fs::remove_all(out2);
}

// The certified rate from paper-sim's start (its own box and ρ_b; the offline run is the
// certified controller on the exact plant, whose every step meets the filter's constraint): the
// run cannot be slower than the bound, t_cert = N T, and the report states it. Measured at
// α = 1e-4: N = 100241, t_cert = 200.482 s against 1.892 s (a bound 106× the run).
TEST(CertifyCli, TheCertifiedRateBoundsTheOfflineRunFromTheStart) {
  const fs::path out = Tmp("sim_rate");
  const Result r = RunCli("certify " + std::string(LYAPAC_SOURCE_DIR) +
                          "/scenarios/paper-sim.yaml --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("certified rate: from the start"), std::string::npos) << r.out;
  const lyapunov::Certificate c = reports::ReadCertificate((out / "certificate.json").string());
  ASSERT_TRUE(c.rate.holds) << c.rate.why_not;
  EXPECT_GT(c.rate.from_error_m, 1.0);  // paper-sim starts 1.5 m from the ellipse
  EXPECT_EQ(c.rate.steps, lyapunov::CertifiedSteps(c.filter, c.rate.from_error_m, 0.01));
  EXPECT_DOUBLE_EQ(c.rate.t_cert_s, c.rate.steps * c.filter.sample_time_s);
  ASSERT_FALSE(std::isnan(c.rate.measured_s));
  EXPECT_LE(c.rate.measured_s, c.rate.t_cert_s);
  std::printf("t_cert %.3f s (%lld steps), offline run %.3f s\n", c.rate.t_cert_s, c.rate.steps,
              c.rate.measured_s);
  fs::remove_all(out);
}

}  // namespace
