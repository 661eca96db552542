// The report's parts: Base64 and HTML escaping, gnuplot's text and log axes, coincident curves,
// a bad scenario writing nothing, and the ac-certified section. The end-to-end run of
// `lyapac report --quick` is tested in quick_report_test.cc.
#include "reports/report.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "controller/certified.h"
#include "reports/certified_section.h"
#include "reports/gnuplot.h"
#include "scenarios/scenario.h"
#include "tests/reports/report_test_text.h"
#include "verify/train.h"

namespace {

namespace fs = std::filesystem;
using lyapac::reports::GnuplotText;
using lyapac::reports::test::Exec;
using lyapac::reports::test::HasFixedPointTicks;
using lyapac::reports::test::PowerOfTenLabels;
using lyapac::reports::test::Slurp;

TEST(Report, Base64MatchesRfc4648Vectors) {
  using lyapac::reports::Base64;
  EXPECT_EQ(Base64(""), "");
  EXPECT_EQ(Base64("f"), "Zg==");
  EXPECT_EQ(Base64("fo"), "Zm8=");
  EXPECT_EQ(Base64("foo"), "Zm9v");
  EXPECT_EQ(Base64("foobar"), "Zm9vYmFy");
  EXPECT_EQ(lyapac::reports::HtmlEscape("<a&\"b\">"), "&lt;a&amp;&quot;b&quot;&gt;");
}

TEST(ReportGnuplot, DataTextIsPrintedLiterallyInSvg) {
  const fs::path dir = fs::temp_directory_path() / "lyapac_gnuplot_text_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string title = "frame base_link, x^2 {ac-certified} @claim_id & ~";
  const std::string legend = "ac_gradient^{T}";
  lyapac::reports::RunGnuplot(dir, "t",
                              lyapac::reports::SvgTerminal() + "set output 't.svg'\nset title " +
                                  GnuplotText(title) + "\nset ylabel 'W_{ao}'\nplot x title " +
                                  GnuplotText(legend) + "\nunset output\n");
  const std::string svg = Slurp(dir / "t.svg");
  // Printed as one text run, not split into sub/superscript tspans; '&' escaped for XML.
  EXPECT_NE(svg.find(">frame base_link, x^2 {ac-certified} @claim_id &amp; ~<"), std::string::npos)
      << svg.substr(0, 4000);
  EXPECT_NE(svg.find(">ac_gradient^{T}<"), std::string::npos);
  // Fixed text keeps its markup: W_{ao} is W with a subscript.
  EXPECT_NE(svg.find(">W</tspan>"), std::string::npos);
}

TEST(ReportGnuplot, LogAxisTicksArePowersOfTen) {
  const fs::path dir = fs::temp_directory_path() / "lyapac_gnuplot_log_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  lyapac::reports::RunGnuplot(dir, "t",
                              lyapac::reports::SvgTerminal() + "set output 't.svg'\n" +
                                  lyapac::reports::LogAxisY() + "plot [0:14] 10*exp(-x)\n" +
                                  lyapac::reports::LinearAxisY() + "unset output\n");
  const std::string svg = Slurp(dir / "t.svg");
  EXPECT_GE(PowerOfTenLabels(svg), 6) << svg.substr(0, 4000);
  EXPECT_FALSE(HasFixedPointTicks(svg));
}

TEST(ReportGnuplot, CoincidentCurvesAreNamed) {
  using lyapac::reports::CoincidentSeries;
  const std::vector<double> a{1.0, 0.1, 1e-3}, b{1.0, 0.1 * (1 + 1e-9), 1e-3}, c{1.0, 0.2, 1e-3};
  const std::vector<int> with = CoincidentSeries({a, c, b});
  EXPECT_EQ(with, (std::vector<int>{-1, -1, 0}));
  const std::vector<std::string> names{"ac-gradient", "clik", "ac-combined"};
  EXPECT_EQ(lyapac::reports::CoincidenceLegend(names, with)[2],
            "ac-combined (= ac-gradient, coincident)");
  const std::string note = lyapac::reports::CoincidenceNote(names, with);
  EXPECT_NE(note.find("ac-gradient and ac-combined coincide to plotting precision"),
            std::string::npos)
      << note;
  EXPECT_EQ(lyapac::reports::CoincidenceNote(names, {-1, -1, -1}), "");
}

TEST(Report, BadScenarioWritesNothing) {
  const fs::path out = fs::temp_directory_path() / "lyapac_report_bad";
  fs::remove_all(out);
  int st = 0;
  const std::string log =
      Exec(std::string(LYAPAC_CLI_PATH) + " report " + LYAPAC_SOURCE_DIR +
               "/scenarios/paper-sim.yaml --quick --set cost.R=-1 --out " + out.string(),
           &st);
  EXPECT_EQ(st, 2) << log;
  EXPECT_NE(log.find("cost.R"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace

// The ac-certified section: the ablation table, and the certificate it is given (or the note).
TEST(CertifiedSection, ShowsTheAblationAndTheCertificateItIsGiven) {
  const auto s = lyapac::scenarios::LoadScenario(
      std::string(LYAPAC_SOURCE_DIR) + "/scenarios/paper-sim.yaml", {"duration_s=5"});
  const fs::path file = fs::temp_directory_path() /
                        ("lyapac_certified_section_" + std::to_string(::getpid()) + ".json");
  {
    std::ofstream out(file);
    out << R"({"holds": true, "radius_m": 5e-05, "alpha": 0.0001,
      "region": {"q_min_rad": [-6, -1.5, -1.7, -0.1, -1.6, -6], "q_max_rad": [6, 0.1, 0.2, 1.3, 0.1, 6],
                 "sigma_min_m": 0.1, "error_max_m": 2.0, "G_max_m": 0.0002},
      "certified_region": {"proved_leaves": 248, "excluded_leaves": 46, "undecided_leaves": 1236},
      "search": {"error": {"counts": {"explored": 31, "proved": 16, "failed": 0}}},
      "runs": [{"controller": "ac-certified", "covered": true, "covered_from_s": 0,
                "steps_in_region": 1813, "steps_in_ball": 8187, "steps_uncovered": 0}],
      "wall_time_s": 0.2, "git_revision": "abc", "first_failure": null})";
  }
  const auto with = lyapac::reports::CertifiedSection(s, file.string(), 0.0, nullptr);
  fs::remove(file);
  EXPECT_NE(with.markdown.find("holds **true**"), std::string::npos) << with.markdown;
  EXPECT_NE(with.markdown.find("248 / 46 / 1236"), std::string::npos) << with.markdown;
  EXPECT_NE(with.markdown.find("q3 ∈ [-1.7, 0.2]"), std::string::npos) << with.markdown;
  EXPECT_NE(with.markdown.find("covered **yes** from t = 0 s"), std::string::npos);
  EXPECT_NE(with.html.find("<table>"), std::string::npos);
  ASSERT_EQ(with.json["ablation"].size(), 3u);
  EXPECT_EQ(with.json["ablation"][0]["controller"], "ac-certified");
  EXPECT_EQ(with.json["certificate_holds"], true);
  // Learning against the filter alone is decided by the numbers in the table.
  const double learned = with.json["ablation"][0]["sum_psi_after_30s"];
  const double filter_only = with.json["ablation"][1]["sum_psi_after_30s"];
  EXPECT_EQ(with.json["learning_beats_filter_only"].get<bool>(), learned < filter_only);
  const auto without = lyapac::reports::CertifiedSection(s, "", 0.0, nullptr);
  EXPECT_NE(without.markdown.find("No certificate was given"), std::string::npos);
  EXPECT_THROW(lyapac::reports::CertifiedSection(s, "/nonexistent/certificate.json", 0.0, nullptr),
               std::invalid_argument);
}

// With trained weights: trained, untrained, filter-only and prior rows, each with its gap against
// the same best-known optimum.
TEST(CertifiedSection, WithWeightsComparesTrainedUntrainedFilterAndPrior) {
  auto s = lyapac::scenarios::LoadScenario(
      std::string(LYAPAC_SOURCE_DIR) + "/scenarios/paper-sim.yaml", {"duration_s=5"});
  lyapac::verify::TrainOptions o;
  o.horizon_s = o.data_end_s = 1.0;
  o.label_horizon_s = 0.3;
  o.perturbation_every_steps = 100;
  o.multi_start.perturbed_starts = 1;
  const lyapac::verify::TrainResult r = lyapac::verify::TrainCorrection(s.run(), o);
  s.options.Mutable<lyapac::controller::CertifiedOptions>().correction =
      std::make_shared<lyapac::controller::TrainedCorrection>(r.correction);
  const auto sec = lyapac::reports::CertifiedSection(s, "", 1.0, nullptr);
  ASSERT_EQ(sec.json["ablation"].size(), 4u);
  EXPECT_EQ(sec.json["trained"], true);
  EXPECT_EQ(sec.json["ablation"][0]["controller"], "ac-certified (trained)");
  EXPECT_EQ(sec.json["ablation"][1]["controller"], "ac-certified (untrained)");
  EXPECT_EQ(sec.json["ablation"][2]["controller"], "ac-certified-filter");
  EXPECT_EQ(sec.json["ablation"][3]["controller"], "ac-certified-prior");
  const double trained = sec.json["ablation"][0]["relative_gap"];
  const double untrained = sec.json["ablation"][1]["relative_gap"];
  const double prior = sec.json["ablation"][3]["relative_gap"];
  EXPECT_LT(trained, untrained);
  EXPECT_LT(trained, prior);
  EXPECT_TRUE(sec.json["learning_gap_beats_prior"].get<bool>());
  EXPECT_NE(sec.markdown.find("ac-certified (untrained)"), std::string::npos);
}
