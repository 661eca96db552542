// cli/expectations.h without the CLI around it: parsing --expect, judging verdicts, the JUnit
// XML (escaping, one case per verdict, failure or passed, the stage's time), the gap expectation.
#include "cli/expectations.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "cli/commands.h"

namespace lyapac::cli {
namespace {

using verify::Verdict;
using verify::VerdictStatus;

constexpr verify::ClaimSource kIds = verify::ClaimSource::kVerify;

TEST(Expectations, ParseAcceptsHoldsAndFailsAndNamesBadInput) {
  const auto e = ParseExpectations({"bound_21=fails", "gamma_condition=holds"}, kIds);
  ASSERT_EQ(e.size(), 2u);
  EXPECT_EQ(e[0].claim, "bound_21");
  EXPECT_EQ(e[0].status, VerdictStatus::kFails);
  EXPECT_EQ(e[1].status, VerdictStatus::kHolds);
  auto message = [](const std::vector<std::string>& v) {
    try {
      ParseExpectations(v, kIds);
    } catch (const UsageError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  std::string all;
  for (const std::string& id : verify::ClaimIds(kIds)) all += (all.empty() ? "" : ", ") + id;
  EXPECT_EQ(message({"bound21=holds"}),
            "--expect: unknown claim id 'bound21' (did you mean bound_21?) (expected one of " +
                all + ")");
  EXPECT_EQ(message({"zzzzzzzz=holds"}),
            "--expect: unknown claim id 'zzzzzzzz' (expected one of " + all + ")");
  EXPECT_EQ(message({"bound_21=not applicable"}),
            "--expect bound_21: expected holds or fails, got 'not applicable'");
  EXPECT_EQ(message({"=holds"}), "--expect: expected CLAIM=holds|fails, got '=holds'");
  EXPECT_EQ(message({"bound_21=holds", "bound_21=holds"}),
            "--expect: claim 'bound_21' given twice");
}

TEST(Expectations, XmlEscapeCoversMarkupQuotesAndControlCharacters) {
  EXPECT_EQ(XmlEscape("a<b>&\"c\"'d'"), "a&lt;b&gt;&amp;&quot;c&quot;&apos;d&apos;");
  EXPECT_EQ(XmlEscape("tab\tnl\ncr\r"), "tab\tnl\ncr\r");
  EXPECT_EQ(XmlEscape(std::string("x\x01y\x1f", 4)), "x\xEF\xBF\xBDy\xEF\xBF\xBD");
  EXPECT_EQ(XmlEscape("‖e‖ ≤ r"), "‖e‖ ≤ r");  // UTF-8 passes through
}

std::vector<Verdict> Verdicts() {
  return {{"gamma_condition", "Γ > Γ_min", VerdictStatus::kHolds, "Γ = 2 > 1", ""},
          {"bound_21", "(21)", VerdictStatus::kFails, "margin 5 < 7 & \"worse\"",
           "counterexamples/dL_1.json"}};
}

TEST(Expectations, JudgedCasesAndJunitXml) {
  const auto e = ParseExpectations({"bound_21=holds", "trajectory_uub=fails"}, kIds);
  const ExpectationReport r =
      JudgeExpectations("lyapac verify", "sim.yaml", Verdicts(), e, "run", 2.5);
  ASSERT_EQ(r.cases.size(), 3u);  // two verdicts, one expected claim without a verdict
  EXPECT_EQ(r.expectations, 2);
  EXPECT_EQ(r.unmet, 2);
  EXPECT_FALSE(r.all_met());
  EXPECT_TRUE(r.cases[0].met);  // no expectation
  EXPECT_EQ(r.cases[1].message,
            "expected holds, got fails: margin 5 < 7 & \"worse\" (counterexample: "
            "run/counterexamples/dL_1.json)");
  EXPECT_FALSE(r.cases[2].has_verdict);
  const std::string xml = JunitXml(r);
  EXPECT_NE(xml.find("<testsuites name=\"lyapac verify\" tests=\"3\" failures=\"2\" errors=\"0\" "
                     "skipped=\"0\" time=\"2.500000\">"),
            std::string::npos)
      << xml;
  EXPECT_NE(xml.find("<testcase classname=\"lyapac.verify\" name=\"bound_21\" time=\"2.500000\">\n"
                     "      <failure type=\"expectation\" message=\"expected holds, got fails: "
                     "margin 5 &lt; 7 &amp; &quot;worse&quot; (counterexample: "
                     "run/counterexamples/dL_1.json)\">"),
            std::string::npos)
      << xml;
  // Without an expectation: a passed case, its verdict in system-out.
  EXPECT_NE(
      xml.find("name=\"gamma_condition\" time=\"2.500000\">\n      <system-out>no --expect "
               "for this claim (reported, not judged)\nclaim: Γ &gt; Γ_min\nverdict: holds\n"),
      std::string::npos)
      << xml;
  EXPECT_EQ(xml.find("<skipped"), std::string::npos) << xml;
  EXPECT_NE(xml.find("got no verdict"), std::string::npos) << xml;
  const ExpectationReport ok =
      JudgeExpectations("lyapac verify", "sim.yaml", Verdicts(),
                        ParseExpectations({"bound_21=fails"}, kIds), "", 1e-4);
  EXPECT_TRUE(ok.all_met());
  EXPECT_EQ(JunitXml(ok).find("<failure"), std::string::npos);
  EXPECT_NE(JunitXml(ok).find("time=\"0.000100\""), std::string::npos) << JunitXml(ok);
}

TEST(Expectations, JunitFileIsTheWriterGapReuses) {
  verify::GapResult g;
  g.scenario_name = "paper-sim";
  g.optimum.status = solvers::SolverStatus::kOptimal;
  g.optimum.cost = 100.0;
  g.controllers.resize(1);
  g.controllers[0].name = "clik";
  g.controllers[0].relative_gap = 0.2;
  const ExpectationReport r = GapExpectationReport(g, 0.25, 0.75);
  ASSERT_EQ(r.cases.size(), 1u);
  EXPECT_EQ(r.cases[0].id, "gap_below:clik");
  EXPECT_TRUE(r.all_met());
  const std::string path = ::testing::TempDir() + "/lyapac_gap_junit.xml";
  WriteJunitFile(path, r);
  std::ifstream in(path);
  const std::string xml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(xml, JunitXml(r));
  EXPECT_NE(xml.find("name=\"gap_below:clik\" time=\"0.750000\""), std::string::npos) << xml;
  std::remove(path.c_str());
}

TEST(Expectations, GapExpectationAndThreshold) {
  verify::GapResult r;
  r.horizon_s = 0.1;
  r.optimum.status = solvers::SolverStatus::kOptimal;
  r.optimum.cost = 100.0;
  r.controllers.resize(2);
  r.controllers[0].name = "clik";
  r.controllers[0].relative_gap = 0.2;
  r.controllers[1].name = "dls";
  r.controllers[1].relative_gap = 0.3;
  EXPECT_THROW(FinishExpectations(GapExpectationReport(r, 0.25, 0.0), ""), ExitStatus);
  EXPECT_NO_THROW(FinishExpectations(GapExpectationReport(r, 0.31, 0.0), ""));
  EXPECT_THROW(CheckGapThreshold(0.0), UsageError);
  EXPECT_THROW(CheckGapThreshold(std::nan("")), UsageError);
  EXPECT_NO_THROW(CheckGapThreshold(0.25));
}

}  // namespace
}  // namespace lyapac::cli
