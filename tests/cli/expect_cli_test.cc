// --expect CLAIM=holds|fails and --junit FILE of lyapac verify and certify, and gap
// --expect-gap-below X, end to end: exit status 0 only when every expectation is met, 1 when one
// is not, 2 for bad input (naming it, writing nothing); the JUnit file is well-formed XML with one
// test case per verdict and the evidence in the failure message.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace {

namespace fs = std::filesystem;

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

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A directory of its own per test process (ctest runs the cases in parallel processes),
// removed when the process ends.
fs::path Root() {
  return fs::temp_directory_path() / ("lyapac_expect_cli_" + std::to_string(::getpid()));
}
struct RemoveRoot : ::testing::Environment {
  void TearDown() override { fs::remove_all(Root()); }
};
[[maybe_unused]] const ::testing::Environment* const kRemoveRoot =
    ::testing::AddGlobalTestEnvironment(new RemoveRoot);

fs::path Tmp(const std::string& name) {
  const fs::path d = Root() / name;
  fs::remove_all(d);
  fs::create_directories(d.parent_path());
  return d;
}

// The <testcase> element named `name` of a JUnit file ("" when there is none).
std::string TestCase(const std::string& xml, const std::string& name) {
  const std::size_t b = xml.find("name=\"" + name + "\"");
  if (b == std::string::npos) return "";
  const std::size_t e = xml.find("</testcase>", b);
  return xml.substr(b, e == std::string::npos ? std::string::npos : e - b);
}

// The `time` attribute of the first element in `xml` that has one (−1 when there is none).
double TimeOf(const std::string& xml) {
  const std::size_t b = xml.find("time=\"");
  return b == std::string::npos ? -1.0 : std::strtod(xml.c_str() + b + 6, nullptr);
}

// Well-formed XML, judged by an independent parser (libxml2's xmllint).
void ExpectWellFormed(const fs::path& file) {
  if (std::system("command -v xmllint > /dev/null 2>&1") != 0) {
    GTEST_SKIP() << "xmllint (libxml2-utils) not installed: cannot check well-formedness";
  }
  const std::string cmd = "xmllint --noout " + file.string() + " 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << Slurp(file);
}

const std::string kVerify = std::string(LYAPAC_SOURCE_DIR) +
                            "/scenarios/paper-sim.yaml --samples 120 --seed 3 --horizon-steps 10 "
                            "--jacobian-samples 1000 --no-trajectory --no-discretization "
                            "--falsify-local-evals 50 --falsify-global-evals 100 --quiet";

TEST(ExpectCli, VerifyBound21HoldsIsNotMetAndTheJunitCaseFailsWithTheEvidence) {
  const fs::path out = Tmp("holds"), junit = Tmp("holds.xml");
  const Result r = RunCli("verify " + kVerify + " --out " + out.string() +
                          " --expect bound_21=holds --junit " + junit.string());
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("expect bound_21=holds: NOT MET"), std::string::npos) << r.out;
  ASSERT_TRUE(fs::exists(junit)) << r.out;
  const std::string xml = Slurp(junit);
  ExpectWellFormed(junit);
  const std::string c = TestCase(xml, "bound_21");
  ASSERT_FALSE(c.empty()) << xml;
  EXPECT_NE(c.find("<failure type=\"expectation\" message=\"expected holds, got fails: holds in "),
            std::string::npos)
      << c;
  EXPECT_NE(c.find("worst sampled margin"), std::string::npos) << c;
  EXPECT_NE(c.find("counterexample: " + (out / "counterexamples").string()), std::string::npos)
      << c;
  // One test case per verdict: every claim of the run (trajectory and discretisation skipped).
  EXPECT_NE(xml.find("failures=\"1\""), std::string::npos) << xml;
  // A verdict without an expectation is a passed case with its verdict in system-out.
  EXPECT_FALSE(TestCase(xml, "assumption_1").empty());
  EXPECT_EQ(xml.find("<skipped"), std::string::npos) << xml;
  EXPECT_NE(TestCase(xml, "assumption_1").find("<system-out>no --expect for this claim"),
            std::string::npos)
      << TestCase(xml, "assumption_1");
  EXPECT_NE(xml.find("skipped=\"0\""), std::string::npos) << xml;
  // time: the stage's measured wall time, on the suite and on every case.
  const double suite_s = TimeOf(xml.substr(xml.find("<testsuite ")));
  EXPECT_GT(suite_s, 0.0) << xml;
  EXPECT_EQ(TimeOf(TestCase(xml, "bound_21")), suite_s) << xml;
  EXPECT_TRUE(TestCase(xml, "trajectory_uub").empty()) << "skipped stage, no verdict";
  EXPECT_TRUE(fs::exists(out / "verify.json"));
}

TEST(ExpectCli, VerifyBound21FailsIsMet) {
  const fs::path out = Tmp("fails"), junit = Tmp("fails.xml");
  const Result r =
      RunCli("verify " + kVerify + " --out " + out.string() +
             " --expect bound_21=fails --expect gamma_condition=holds --junit " + junit.string());
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("2 of 2 expectations met"), std::string::npos) << r.out;
  const std::string xml = Slurp(junit);
  ExpectWellFormed(junit);
  EXPECT_EQ(xml.find("<failure"), std::string::npos) << xml;
  EXPECT_NE(xml.find("failures=\"0\""), std::string::npos) << xml;
  EXPECT_EQ(TestCase(xml, "bound_21").find("<skipped"), std::string::npos);
}

TEST(ExpectCli, VerifyMergeTakesTheExpectations) {
  const fs::path s0 = Tmp("shard0"), s1 = Tmp("shard1"), merged = Tmp("merged");
  const fs::path junit = Tmp("merged.xml");
  ASSERT_EQ(RunCli("verify " + kVerify + " --shard 0/2 --out " + s0.string()).status, 0);
  ASSERT_EQ(RunCli("verify " + kVerify + " --shard 1/2 --out " + s1.string()).status, 0);
  Result r = RunCli("verify-merge " + s0.string() + " " + s1.string() + " --out " +
                    merged.string() + " --expect bound_21=fails --junit " + junit.string());
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_FALSE(TestCase(Slurp(junit), "bound_21").empty());
  r = RunCli("verify-merge " + s0.string() + " " + s1.string() + " --out " + merged.string() +
             " --expect bound_21=holds");
  EXPECT_EQ(r.status, 1) << r.out;
}

TEST(ExpectCli, VerifyExpectedClaimWithoutVerdictIsNotMet) {
  const fs::path out = Tmp("noverdict"), junit = Tmp("noverdict.xml");
  const Result r = RunCli("verify " + kVerify + " --out " + out.string() +
                          " --expect trajectory_uub=fails --junit " + junit.string());
  EXPECT_EQ(r.status, 1) << r.out;
  const std::string c = TestCase(Slurp(junit), "trajectory_uub");
  EXPECT_NE(c.find("got no verdict"), std::string::npos) << c;
}

TEST(ExpectCli, VerifyBadExpectationsExitTwoNamingThemAndWriteNothing) {
  const fs::path out = Tmp("bad"), junit = Tmp("bad.xml");
  const std::string base =
      "verify " + kVerify + " --out " + out.string() + " --junit " + junit.string();
  Result r = RunCli(base + " --expect bound_22=holds");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("unknown claim id 'bound_22'"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("bound_21"), std::string::npos) << "lists the known ids: " << r.out;
  for (const char* typo : {"bound21", "BOUND21", "Bound_21"}) {
    r = RunCli(base + " --expect " + typo + "=holds");
    EXPECT_EQ(r.status, 2) << typo << ": " << r.out;
    EXPECT_NE(r.out.find("unknown claim id '" + std::string(typo) + "' (did you mean bound_21?)"),
              std::string::npos)
        << r.out;
  }
  r = RunCli(base + " --expect bound_21=maybe");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("--expect bound_21: expected holds or fails, got 'maybe'"),
            std::string::npos)
      << r.out;
  r = RunCli(base + " --expect bound_21");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("expected CLAIM=holds|fails, got 'bound_21'"), std::string::npos) << r.out;
  r = RunCli(base + " --expect bound_21=holds --expect bound_21=fails");
  EXPECT_EQ(r.status, 2) << r.out;
  r = RunCli(base + " --expect bound_21=holds --shard 0/2");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("verify-merge"), std::string::npos) << r.out;
  r = RunCli("verify " + kVerify + " --out " + out.string() + " --junit " +
             (out.parent_path() / "no_such_dir" / "x.xml").string());
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("--junit"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(junit));
}

// paper-sim's filter over a small joint box on its trajectory (as certify_cli_test.cc): the
// certificate holds, and without the remainder term it does not.
const std::string kCertify =
    std::string(LYAPAC_SOURCE_DIR) +
    "/scenarios/paper-sim.yaml --set certificate.joint_box_rad=[[-3.2,3.2],[-1.75,-1.6],[1.0,1.2],"
    "[0.6,0.8],[-1.0,-0.8],[-3.2,3.2]] --set certificate.sigma_min_m=0.1 "
    "--set certificate.error_max_m=0.05 --max-boxes 20000";

TEST(ExpectCli, CertifyExpectationsDecideTheExitStatus) {
  const fs::path out = Tmp("cert"), junit = Tmp("cert.xml");
  // paper-sim's run starts at q = 0, outside this box, and never enters it: not covered (a step
  // inside the ball counts only with q in the region, where the filter is proved feasible).
  Result r =
      RunCli("certify " + kCertify + " --out " + out.string() +
             " --expect certificate=holds --expect runs_covered=fails --junit " + junit.string());
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("0 in region, 0 in ball, 10000 uncovered"), std::string::npos) << r.out;
  // Why, on the console and in certificate.md: the joint, its value, the bound and the step.
  const std::string why =
      "Run ac-certified is not covered: it never enters the region; at its first step, step 0 "
      "(t = 0 s), q2 (upper_arm) = 0 rad leaves the joint box [-1.75 rad, -1.6 rad] above its "
      "upper bound -1.6 rad";
  EXPECT_NE(r.out.find(why), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("`--expect runs_covered=holds` makes the exit status fail on it"),
            std::string::npos)
      << r.out;
  EXPECT_NE(Slurp(out / "certificate.md").find(why), std::string::npos);
  EXPECT_GT(TimeOf(TestCase(Slurp(junit), "certificate")), 0.0);
  ExpectWellFormed(junit);
  EXPECT_FALSE(TestCase(Slurp(junit), "invariant_ball").empty());
  const fs::path broken = Tmp("cert_broken");
  const std::string no_remainder = " --set ac_certified.include_remainder=false";
  r = RunCli("certify " + kCertify + no_remainder + " --out " + broken.string() +
             " --expect certificate=holds --junit " + junit.string());
  EXPECT_EQ(r.status, 1) << r.out;
  const std::string c = TestCase(Slurp(junit), "certificate");
  EXPECT_NE(c.find("<failure type=\"expectation\" message=\"expected holds, got fails"),
            std::string::npos)
      << c;
  EXPECT_NE(c.find("first failure: P3"), std::string::npos) << c;
  // Expected to fail, it fails: exit 0 (without --expect the status would be 1).
  r = RunCli("certify " + kCertify + no_remainder + " --out " + broken.string() +
             " --expect certificate=fails");
  EXPECT_EQ(r.status, 0) << r.out;
  r = RunCli("certify " + kCertify + " --out " + Tmp("cert_bad").string() +
             " --expect bound_21=holds");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("unknown claim id 'bound_21'"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(Tmp("cert_bad")));
}

TEST(ExpectCli, GapExpectGapBelow) {
  const std::string gap = "gap " + std::string(LYAPAC_SOURCE_DIR) +
                          "/scenarios/paper-sim.yaml --horizon-s 0.05 --controllers clik --out ";
  Result r = RunCli(gap + Tmp("gap_wide").string() + " --expect-gap-below 1e6");
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("expect gap_below:clik=holds: met"), std::string::npos) << r.out;
  r = RunCli(gap + Tmp("gap_tight").string() + " --expect-gap-below 1e-12");
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("NOT MET (expected holds, got fails: relative gap "), std::string::npos)
      << r.out;
  for (const char* bad : {"-1", "0", "inf"}) {
    const fs::path d = Tmp("gap_bad");
    r = RunCli(gap + d.string() + " --expect-gap-below " + bad);
    EXPECT_EQ(r.status, 2) << bad << ": " << r.out;
    EXPECT_NE(r.out.find("--expect-gap-below"), std::string::npos) << r.out;
    EXPECT_FALSE(fs::exists(d));
  }
  // gap --junit: one case per gap_below:<controller>, failed when not met, time > 0; alone it
  // is refused naming what it needs.
  const fs::path xml = Tmp("gap.xml");
  r = RunCli("gap " + std::string(LYAPAC_SOURCE_DIR) +
             "/scenarios/paper-sim.yaml --horizon-s 0.05 --controllers clik,dls --out " +
             Tmp("gap_junit").string() + " --expect-gap-below 1e-12 --junit " + xml.string());
  EXPECT_EQ(r.status, 1) << r.out;
  const std::string junit = Slurp(xml);
  EXPECT_NE(junit.find("name=\"gap_below:clik\""), std::string::npos) << junit;
  EXPECT_NE(junit.find("name=\"gap_below:dls\""), std::string::npos) << junit;
  EXPECT_NE(junit.find("<failure"), std::string::npos) << junit;
  EXPECT_EQ(junit.find("time=\"0.000000\""), std::string::npos) << junit;
  const fs::path alone = Tmp("gap_junit_alone");
  r = RunCli(gap + alone.string() + " --junit " + xml.string() + "2");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("--junit: expected --expect-gap-below X beside it"), std::string::npos)
      << r.out;
  EXPECT_FALSE(fs::exists(alone));
}

}  // namespace
