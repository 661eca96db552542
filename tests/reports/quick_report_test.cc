// The main job's report end to end: `lyapac report --quick` writes a complete run directory,
// the page loads in headless Chromium with every image decoded and no console message, fits
// the window at 1280 px and 800 px (screenshots saved next to the report), and the figures and
// tables follow issue 17: data names printed literally by gnuplot, powers-of-ten ticks on log
// axes, one notation for the claims and evidence, coincident curves named, gap figures captioned.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>

#include "tests/reports/report_test_text.h"

namespace {

namespace fs = std::filesystem;
using lyapac::reports::test::CodePoints;
using lyapac::reports::test::Exec;
using lyapac::reports::test::HasFixedPointTicks;
using lyapac::reports::test::PowerOfTenLabels;
using lyapac::reports::test::Slurp;

// One `lyapac report --quick` shared by the tests below. Under ctest the fixture test
// reports.quick_report writes it once (FIXTURES_SETUP) and every test process reads it from
// LYAPAC_QUICK_REPORT_DIR without writing into it; run by hand without that variable, the
// process writes its own report first.
class QuickReport : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (const char* dir = std::getenv("LYAPAC_QUICK_REPORT_DIR"); dir != nullptr && *dir) {
      out_ = new fs::path(dir);
      log_ = new std::string("the fixture test reports.quick_report wrote " + out_->string() +
                             " (its own output is in ctest's log)");
      status_ = fs::exists(*out_ / "index.html") ? 0 : -1;
      owned_ = false;
    } else {
      out_ = new fs::path(fs::temp_directory_path() /
                          ("lyapac_report_test_" + std::to_string(::getpid())));
      fs::remove_all(*out_);
      int st = 0;
      log_ = new std::string(Exec(std::string(LYAPAC_CLI_PATH) + " report " + LYAPAC_SOURCE_DIR +
                                      "/scenarios/paper-sim.yaml --quick --out " + out_->string(),
                                  &st));
      status_ = st;
      owned_ = true;
    }
  }
  static void TearDownTestSuite() {
    std::error_code ec;
    if (owned_) fs::remove_all(*out_, ec);
    delete out_;
    delete log_;
  }
  void SetUp() override { ASSERT_EQ(status_, 0) << *log_; }
  // Runs headless Chromium on index.html at a window width; returns the dumped DOM. Its profile
  // is the process's own, outside the shared report directory.
  static std::string Chromium(const std::string& args, int* st) {
    const fs::path ud =
        fs::temp_directory_path() / ("lyapac_report_chromium_" + std::to_string(::getpid()));
    const std::string dom = Exec(
        "timeout 120 chromium --headless --no-sandbox --disable-gpu --disable-quic "
        "--no-first-run --disable-background-networking --disable-component-update "
        "--disable-sync --hide-scrollbars --user-data-dir=" +
            ud.string() + " " + args + " file://" + (*out_ / "index.html").string(),
        st);
    fs::remove_all(ud);
    return dom;
  }
  // The verification section of report.md (its verdict table and what follows).
  static std::string VerifySectionMarkdown() {
    const std::string md = Slurp(*out_ / "report.md");
    const size_t a = md.find("## Verification");
    const size_t b = md.find("\n## ", a + 1);
    return a == std::string::npos ? "" : md.substr(a, b - a);
  }
  static inline fs::path* out_ = nullptr;
  static inline std::string* log_ = nullptr;
  static inline int status_ = -1;
  static inline bool owned_ = false;
};

TEST_F(QuickReport, IsCompleteAndLoadsInChromium) {
  const fs::path& out = *out_;
  for (const char* f : {"index.html", "report.md", "report.json", "scenario.yaml", "screenshot.png",
                        "figures/error_all_controllers.png", "figures/error_all_controllers.svg",
                        "sim/clik/steps.csv", "sim/clik/summary.json", "gap/error_norm.svg"}) {
    EXPECT_TRUE(fs::exists(out / f)) << f;
  }
  const auto j = nlohmann::json::parse(Slurp(out / "report.json"));
  ASSERT_TRUE(j.contains("controllers"));
  EXPECT_TRUE(j["controllers"].contains("ac-lyapunov"));
  EXPECT_TRUE(j["provenance"].contains("git_revision"));
  EXPECT_EQ(j["controllers"]["clik"]["steps"], 2500);  // --quick: 5 s at 2 ms
  // Six AC panels plus the all-controller error panel, each PNG and SVG.
  int png = 0;
  for (const auto& e : fs::directory_iterator(out / "figures"))
    png += e.path().extension() == ".png";
  EXPECT_EQ(png, 7);
  const std::string html = Slurp(out / "index.html");
  std::regex img("<img ");
  const auto n_img =
      std::distance(std::sregex_iterator(html.begin(), html.end(), img), std::sregex_iterator());
  // The seven simulation figures plus the gap study's plots.
  EXPECT_GE(n_img, 9);
  ASSERT_TRUE(j.contains("sections"));
  bool has_gap = false, has_verify = false;
  for (const auto& [title, sec] : j["sections"].items()) {
    has_gap = has_gap || title.rfind("Optimality gap", 0) == 0;
    has_verify = has_verify || title.rfind("Verification", 0) == 0;
  }
  EXPECT_TRUE(has_gap && has_verify);
  EXPECT_TRUE(fs::exists(out / "gap/gap.json"));
  EXPECT_TRUE(fs::exists(out / "verify/verify.json"));
  int st = 0;
  const std::string dom = Chromium("--enable-logging=stderr --v=0 --dump-dom", &st);
  ASSERT_EQ(st, 0) << dom.substr(0, 2000);
  EXPECT_NE(dom.find("data-images=\"" + std::to_string(n_img) + "/" + std::to_string(n_img) + "\""),
            std::string::npos)
      << "not every image decoded";
  EXPECT_EQ(dom.find(":CONSOLE"), std::string::npos) << "the page logged to the console";
}

// At 1280 px and 800 px the page is no wider than the window (the page records
// documentElement.scrollWidth and innerWidth once loaded); both screenshots are kept in the
// test's output directory for a reader to look at.
TEST_F(QuickReport, FitsTheWindowAt1280And800Pixels) {
  EXPECT_NE(Slurp(*out_ / "index.html").find("overflow-wrap:anywhere"), std::string::npos);
  for (int width : {1280, 800}) {
    const std::string size = " --window-size=" + std::to_string(width) + ",3000";
    int st = 0;
    const std::string dom = Chromium(size + " --dump-dom", &st);
    ASSERT_EQ(st, 0) << dom.substr(0, 2000);
    std::smatch sw, iw;
    ASSERT_TRUE(std::regex_search(dom, sw, std::regex("data-scroll-width=\"([0-9]+)\"")));
    ASSERT_TRUE(std::regex_search(dom, iw, std::regex("data-inner-width=\"([0-9]+)\"")));
    EXPECT_EQ(std::stoi(iw[1]), width);
    EXPECT_LE(std::stoi(sw[1]), std::stoi(iw[1])) << "horizontal overflow at " << width << " px";
    // The report directory is shared by the test processes and only read: the screenshots go
    // to the test's own output directory and stay there.
    const fs::path shots = fs::temp_directory_path() / "lyapac_report_test_output";
    fs::create_directories(shots);
    const fs::path shot = shots / ("screenshot_" + std::to_string(width) + ".png");
    fs::remove(shot);
    Chromium(size + " --screenshot=" + shot.string(), &st);
    EXPECT_TRUE(fs::exists(shot)) << shot;
    std::cout << "screenshot at " << width << " px: " << shot.string() << "\n";
  }
}

TEST_F(QuickReport, DataNamesAreLiteralInEveryFigure) {
  // Panel (f): "frame base_link" as one text run (issue 17 saw "base" with a subscript "l").
  bool found_path = false;
  for (const auto& e : fs::directory_iterator(*out_ / "figures")) {
    const std::string name = e.path().filename().string();
    if (e.path().extension() != ".svg") continue;
    const std::string svg = Slurp(e.path());
    if (name.find("f_path") != std::string::npos) {
      found_path = true;
      EXPECT_TRUE(std::regex_search(svg, std::regex(">End-effector path vs reference \\([a-z-]+, "
                                                    "frame base_link\\)<")))
          << name;
    }
  }
  EXPECT_TRUE(found_path);
  for (const char* f : {"figures/error_all_controllers.svg", "gap/error_norm.svg"}) {
    const std::string svg = Slurp(*out_ / f);
    EXPECT_NE(svg.find(">ac-certified-filter<"), std::string::npos) << f;
    EXPECT_EQ(svg.find(">ac-certified</tspan>"), std::string::npos) << f;
  }
}

TEST_F(QuickReport, LogAxesUsePowersOfTen) {
  for (const char* f : {"figures/error_all_controllers.svg", "gap/error_norm.svg"}) {
    const std::string svg = Slurp(*out_ / f);
    EXPECT_GE(PowerOfTenLabels(svg), 2) << f;
    EXPECT_FALSE(HasFixedPointTicks(svg)) << f;
  }
}

TEST_F(QuickReport, CoincidentCurvesAreSaidInLegendAndCaption) {
  // ac-gradient and ac-combined are identical under u_d = J⁺G/T (G − G_d = 0).
  const std::string svg = Slurp(*out_ / "figures/error_all_controllers.svg");
  EXPECT_NE(svg.find(">ac-combined (= ac-gradient, coincident)<"), std::string::npos);
  const std::string md = Slurp(*out_ / "report.md");
  EXPECT_NE(md.find("ac-gradient and ac-combined coincide to plotting precision"),
            std::string::npos);
}

TEST_F(QuickReport, GapFiguresAreCaptioned) {
  const std::string md = Slurp(*out_ / "report.md");
  EXPECT_EQ(md.find("![error_norm.png]"), std::string::npos);
  EXPECT_EQ(md.find("![joint_speeds.png]"), std::string::npos);
  EXPECT_NE(md.find("*Tracking error norm ‖e‖ of the best known optimum and of every controller"),
            std::string::npos);
  EXPECT_NE(md.find("*Joint speeds u of the optimum against"), std::string::npos);
  EXPECT_NE(md.find("no terminal term"), std::string::npos);
  EXPECT_NE(md.find("([SVG](gap/error_norm.svg))"), std::string::npos);
  const std::string html = Slurp(*out_ / "index.html");
  EXPECT_NE(html.find("<figcaption>Tracking error norm ‖e‖"), std::string::npos);
  EXPECT_EQ(html.find("<figcaption>error_norm.png"), std::string::npos);
}

TEST_F(QuickReport, VerdictTableUsesTheReportsNotationAndShortCells) {
  const std::string sec = VerifySectionMarkdown();
  ASSERT_FALSE(sec.empty());
  for (const char* unicode : {"‖", "λ_J", "Γ", "ΔL_c", "≤"})
    EXPECT_NE(sec.find(unicode), std::string::npos) << unicode;
  for (const char* ascii : {"||", "<=", ">=", "Gamma", "Delta L", "lambda_J", "!="})
    EXPECT_EQ(sec.find(ascii), std::string::npos) << ascii;
  std::istringstream rows(sec);
  int verdicts = 0;
  for (std::string row; std::getline(rows, row);) {
    if (row.find("| **") == std::string::npos) continue;
    ++verdicts;
    const std::string evidence = row.substr(row.rfind("** | ") + 5);
    EXPECT_LE(CodePoints(evidence), 220u) << row;
    EXPECT_NE(evidence.find("(verify/verify.md#verdicts)"), std::string::npos) << row;
  }
  EXPECT_GE(verdicts, 5);
  // verify.md has the full text; verify.json keeps ASCII ids.
  EXPECT_NE(Slurp(*out_ / "verify/verify.md").find("## Verdicts"), std::string::npos);
  const auto vj = nlohmann::json::parse(Slurp(*out_ / "verify/verify.json"));
  for (const auto& v : vj["verdicts"]) {
    const std::string id = v["id"];
    EXPECT_TRUE(std::regex_match(id, std::regex("[A-Za-z0-9_]+"))) << id;
  }
}

}  // namespace
