// Counterexample files of the lyapac::testing checks, and the JSON helpers they share.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "testing/checks.h"
#include "testing/detail/json_util.h"

namespace lyapac::bounds {

namespace fs = std::filesystem;

std::string DefaultCounterexampleDir() {
  const char* env = std::getenv("LYAPAC_COUNTEREXAMPLE_DIR");
  if (env && *env) return env;
  return (fs::temp_directory_path() / "lyapac_counterexamples").string();
}

namespace {

std::string Sanitize(std::string s) {
  for (char& c : s) {
    const bool ok = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '.' || c == '-';
    if (!ok) c = '_';
  }
  return s;
}

}  // namespace

std::string WriteCounterexampleFile(const std::string& dir, const std::string& check,
                                    const nlohmann::json& content) {
  const fs::path d = dir.empty() ? fs::path(DefaultCounterexampleDir()) : fs::path(dir);
  std::error_code ec;
  fs::create_directories(d, ec);
  std::string stem = check;
  if (const ::testing::TestInfo* t = ::testing::UnitTest::GetInstance()->current_test_info()) {
    stem = std::string(t->test_suite_name()) + "." + t->name() + "." + check;
  }
  const fs::path file = d / (Sanitize(stem) + ".json");
  const fs::path tmp = d / ("." + Sanitize(stem) + ".json.tmp");
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << content.dump(2) << "\n";
    out.close();
    if (!out) throw std::runtime_error("cannot write counterexample file '" + tmp.string() + "'");
  }
  fs::rename(tmp, file, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw std::runtime_error("cannot rename counterexample file to '" + file.string() + "'");
  }
  return file.string();
}

namespace detail_json {

nlohmann::json ReadJsonFile(const std::string& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::invalid_argument("cannot read '" + file + "'");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument("'" + file + "': not JSON (" + e.what() + ")");
  }
}

const nlohmann::json& Field(const nlohmann::json& j, const char* key, const std::string& file) {
  if (!j.is_object() || !j.contains(key)) {
    throw std::invalid_argument("'" + file + "': expected field '" + key + "', got none");
  }
  return j.at(key);
}

}  // namespace detail_json

}  // namespace lyapac::bounds
