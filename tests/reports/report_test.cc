// The main job's report end to end: `lyapac report --quick` writes a complete run directory,
// and the page loads in headless Chromium with every image decoded and no console message.
#include "reports/report.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>

namespace {

namespace fs = std::filesystem;

std::string Exec(const std::string& cmd, int* status) {
  std::string out;
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  char buf[4096];
  while (size_t n = fread(buf, 1, sizeof buf, p)) out.append(buf, n);
  const int st = pclose(p);
  *status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return out;
}

std::string Slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(Report, Base64MatchesRfc4648Vectors) {
  using lyapac::reports::Base64;
  EXPECT_EQ(Base64(""), "");
  EXPECT_EQ(Base64("f"), "Zg==");
  EXPECT_EQ(Base64("fo"), "Zm8=");
  EXPECT_EQ(Base64("foo"), "Zm9v");
  EXPECT_EQ(Base64("foobar"), "Zm9vYmFy");
  EXPECT_EQ(lyapac::reports::HtmlEscape("<a&\"b\">"), "&lt;a&amp;&quot;b&quot;&gt;");
}

TEST(Report, QuickReportIsCompleteAndLoadsInChromium) {
  const fs::path out = fs::temp_directory_path() / "lyapac_report_test";
  fs::remove_all(out);
  int st = 0;
  const std::string log = Exec(std::string(LYAPAC_CLI_PATH) + " report " + LYAPAC_SOURCE_DIR +
                                   "/scenarios/paper-sim.yaml --quick --out " + out.string(),
                               &st);
  ASSERT_EQ(st, 0) << log;
  for (const char* f : {"index.html", "report.md", "report.json", "scenario.yaml", "screenshot.png",
                        "figures/error_all_controllers.png", "figures/error_all_controllers.svg",
                        "sim/clik/steps.csv", "sim/clik/summary.json"}) {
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
  EXPECT_NE(html.find("Verification"), std::string::npos);
  const fs::path ud = out / ".chromium-test";
  const std::string dom = Exec(
      "timeout 120 chromium --headless --no-sandbox --disable-gpu --disable-quic --no-first-run "
      "--disable-background-networking --disable-component-update --disable-sync --user-data-dir=" +
          ud.string() + " --enable-logging=stderr --v=0 --dump-dom file://" +
          (out / "index.html").string(),
      &st);
  fs::remove_all(ud);
  ASSERT_EQ(st, 0) << dom.substr(0, 2000);
  EXPECT_NE(dom.find("data-images=\"" + std::to_string(n_img) + "/" + std::to_string(n_img) + "\""),
            std::string::npos)
      << "not every image decoded";
  EXPECT_EQ(dom.find(":CONSOLE"), std::string::npos) << "the page logged to the console";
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
