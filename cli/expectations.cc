#include "cli/expectations.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <set>
#include <sstream>

#include "cli/commands.h"
#include "reports/run_directory.h"
#include "verify/claims.h"

namespace lyapac::cli {

namespace fs = std::filesystem;
using verify::Verdict;
using verify::VerdictStatus;

void AddExpectationOptions(CLI::App* command, ExpectationArgs* args) {
  command
      ->add_option("--expect", args->expect,
                   "CLAIM=holds|fails: exit 0 only when every expected verdict is met, 1 "
                   "otherwise (repeatable; claim ids as in the README's table)")
      ->allow_extra_args(false);
  command->add_option("--junit", args->junit,
                      "Write a JUnit XML file: one test case per verdict, failed when its "
                      "expectation is not met");
}

namespace {

std::string JoinIds(const std::vector<std::string>& ids) {
  std::string s;
  for (const std::string& id : ids) s += (s.empty() ? "" : ", ") + id;
  return s;
}

}  // namespace

std::vector<Expectation> ParseExpectations(const std::vector<std::string>& values,
                                           verify::ClaimSource source) {
  const std::vector<std::string> known_ids = verify::ClaimIds(source);
  std::vector<Expectation> out;
  std::set<std::string> seen;
  for (const std::string& v : values) {
    const std::size_t eq = v.find('=');
    if (eq == std::string::npos || eq == 0) {
      throw UsageError("--expect: expected CLAIM=holds|fails, got '" + v + "'");
    }
    Expectation e;
    e.claim = v.substr(0, eq);
    const std::string value = v.substr(eq + 1);
    bool known = false;
    for (const std::string& id : known_ids) known = known || id == e.claim;
    if (!known) {
      const std::string near = verify::NearestClaimId(e.claim, source);
      throw UsageError("--expect: unknown claim id '" + e.claim + "'" +
                       (near.empty() ? "" : " (did you mean " + near + "?)") +
                       " (expected one of " + JoinIds(known_ids) + ")");
    }
    if (value == "holds") {
      e.status = VerdictStatus::kHolds;
    } else if (value == "fails") {
      e.status = VerdictStatus::kFails;
    } else {
      throw UsageError("--expect " + e.claim + ": expected holds or fails, got '" + value + "'");
    }
    if (!seen.insert(e.claim).second) {
      throw UsageError("--expect: claim '" + e.claim + "' given twice");
    }
    out.push_back(e);
  }
  return out;
}

void CheckJunitPath(const std::string& path) {
  if (path.empty()) return;
  const fs::path p(path);
  if (p.filename().empty() || fs::is_directory(p)) {
    throw UsageError("--junit: expected a file name, got the directory '" + path + "'");
  }
  const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
  if (!fs::is_directory(dir)) {
    throw UsageError("--junit: expected an existing directory for '" + path + "', got none at '" +
                     dir.string() + "'");
  }
}

namespace {

// The case of a verdict (or of an expected claim without one) under its expectation, if any.
ExpectationCase JudgeCase(const std::string& id, const Verdict* v, const Expectation* e,
                          const std::string& run_dir) {
  ExpectationCase c;
  c.id = id;
  c.has_verdict = v != nullptr;
  if (v) {
    c.verdict = *v;
    c.claim = v->claim;
    if (!v->counterexample_file.empty()) {
      c.counterexample = run_dir.empty() ? v->counterexample_file
                                         : (fs::path(run_dir) / v->counterexample_file).string();
    }
  }
  if (!e) return c;
  c.expected = true;
  c.expected_status = e->status;
  const std::string want(verify::ToString(e->status));
  if (!v) {
    c.met = false;
    c.message = "expected " + want +
                ", got no verdict: the evidence this claim needs was not produced (its stage "
                "was skipped or does not apply to the scenario)";
    return c;
  }
  c.met = v->status == e->status;
  c.message = std::string(c.met ? "met" : "expected " + want) + ", got " +
              std::string(verify::ToString(v->status)) + ": " + v->evidence;
  if (!c.counterexample.empty()) c.message += " (counterexample: " + c.counterexample + ")";
  return c;
}

}  // namespace

ExpectationReport JudgeExpectations(const std::string& suite, const std::string& source,
                                    const std::vector<Verdict>& verdicts,
                                    const std::vector<Expectation>& expectations,
                                    const std::string& run_dir, double wall_time_s) {
  ExpectationReport r;
  r.suite = suite;
  r.source = source;
  r.wall_time_s = wall_time_s;
  auto expectation_of = [&](const std::string& id) -> const Expectation* {
    for (const Expectation& e : expectations) {
      if (e.claim == id) return &e;
    }
    return nullptr;
  };
  std::set<std::string> judged;
  for (const Verdict& v : verdicts) {
    r.cases.push_back(JudgeCase(v.id, &v, expectation_of(v.id), run_dir));
    judged.insert(v.id);
  }
  for (const Expectation& e : expectations) {
    if (!judged.contains(e.claim)) r.cases.push_back(JudgeCase(e.claim, nullptr, &e, run_dir));
  }
  for (const ExpectationCase& c : r.cases) {
    r.expectations += c.expected ? 1 : 0;
    r.unmet += c.met ? 0 : 1;
  }
  return r;
}

std::string XmlEscape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char ch : text) {
    const unsigned char u = static_cast<unsigned char>(ch);
    switch (ch) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        if (u < 0x20 && ch != '\t' && ch != '\n' && ch != '\r') {
          out += "\xEF\xBF\xBD";  // U+FFFD: XML 1.0 has no representation for these
        } else {
          out += ch;
        }
    }
  }
  return out;
}

namespace {

std::string VerdictText(const ExpectationCase& c) {
  if (!c.has_verdict) return "no verdict";
  std::string s =
      std::string(c.expected ? "" : "no --expect for this claim (reported, not judged)\n") +
      "claim: " + c.claim + "\nverdict: " + std::string(verify::ToString(c.verdict.status)) +
      "\nevidence: " + c.verdict.evidence;
  if (!c.counterexample.empty()) s += "\ncounterexample: " + c.counterexample;
  return s;
}

// JUnit's time: decimal seconds (no exponent), microseconds.
std::string JunitSeconds(double s) {
  char b[48];
  std::snprintf(b, sizeof b, "%.6f", std::isfinite(s) && s > 0.0 ? s : 0.0);
  return b;
}

// A case without an expectation passes: a CI report shows it among the passed tests (with its
// verdict in system-out), not among the skipped ones.
void AppendCase(const ExpectationReport& r, const ExpectationCase& c, std::ostringstream* x) {
  std::string classname = r.suite;
  for (char& ch : classname) ch = ch == ' ' ? '.' : ch;
  *x << "    <testcase classname=\"" << XmlEscape(classname) << "\" name=\"" << XmlEscape(c.id)
     << "\" time=\"" << JunitSeconds(r.wall_time_s) << "\">\n";
  if (c.expected && !c.met) {
    *x << "      <failure type=\"expectation\" message=\"" << XmlEscape(c.message) << "\">"
       << XmlEscape(VerdictText(c)) << "</failure>\n";
  }
  *x << "      <system-out>" << XmlEscape(VerdictText(c)) << "</system-out>\n";
  *x << "    </testcase>\n";
}

}  // namespace

std::string JunitXml(const ExpectationReport& r) {
  const std::string time = JunitSeconds(r.wall_time_s);
  std::ostringstream x;
  x << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  x << "<testsuites name=\"" << XmlEscape(r.suite) << "\" tests=\"" << r.cases.size()
    << "\" failures=\"" << r.unmet << "\" errors=\"0\" skipped=\"0\" time=\"" << time << "\">\n";
  x << "  <testsuite name=\"" << XmlEscape(r.suite + " " + r.source) << "\" tests=\""
    << r.cases.size() << "\" failures=\"" << r.unmet << "\" errors=\"0\" skipped=\"0\" time=\""
    << time << "\">\n";
  for (const ExpectationCase& c : r.cases) AppendCase(r, c, &x);
  x << "  </testsuite>\n</testsuites>\n";
  return x.str();
}

std::string ExpectationConsoleReport(const ExpectationReport& r) {
  std::string s;
  for (const ExpectationCase& c : r.cases) {
    if (!c.expected) continue;
    s += "  expect " + c.id + "=" + std::string(verify::ToString(c.expected_status)) + ": " +
         (c.met ? "met" : "NOT MET (" + c.message + ")") + "\n";
  }
  if (r.expectations > 0) {
    s = r.suite + ": " + std::to_string(r.expectations - r.unmet) + " of " +
        std::to_string(r.expectations) + " expectations met\n" + s;
  }
  return s;
}

void WriteJunitFile(const std::string& path, const ExpectationReport& report) {
  reports::WriteFileAtomic(path, JunitXml(report));
}

void FinishExpectations(const ExpectationReport& r, const std::string& junit) {
  if (!junit.empty()) WriteJunitFile(junit, r);
  std::fputs(ExpectationConsoleReport(r).c_str(), stdout);
  std::fflush(stdout);
  if (!r.all_met()) throw ExitStatus{1};
}

// ---- gap ----

void CheckGapThreshold(double x) {
  if (!std::isfinite(x) || x <= 0.0) {
    throw UsageError("--expect-gap-below: expected a finite relative gap > 0, got " +
                     std::to_string(x));
  }
}

ExpectationReport GapExpectationReport(const verify::GapResult& r, double threshold,
                                       double wall_time_s) {
  const std::vector<Verdict> verdicts = verify::GapVerdicts(r, threshold);
  std::vector<Expectation> expectations;
  for (const Verdict& v : verdicts) expectations.push_back({v.id, VerdictStatus::kHolds});
  return JudgeExpectations("lyapac gap", r.scenario_name, verdicts, expectations, "", wall_time_s);
}

}  // namespace lyapac::cli
