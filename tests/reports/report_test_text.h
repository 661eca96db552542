// Helpers of the report tests: running a command, reading a file, and reading gnuplot's SVG.
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <regex>
#include <sstream>
#include <string>

namespace lyapac::reports::test {

// Runs `cmd` through the shell with stderr merged into stdout; returns the output and sets
// *status to the exit status (-1 if it did not exit normally).
inline std::string Exec(const std::string& cmd, int* status) {
  std::string out;
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  char buf[4096];
  while (size_t n = fread(buf, 1, sizeof buf, p)) out.append(buf, n);
  const int st = pclose(p);
  *status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return out;
}

inline std::string Slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Number of code points of UTF-8 text.
inline size_t CodePoints(const std::string& s) {
  size_t n = 0;
  for (unsigned char c : s) n += (c & 0xC0) != 0x80;
  return n;
}

// The SVG's tick labels of the form 10^{n} (gnuplot's enhanced SVG: "10" then a raised tspan).
inline int PowerOfTenLabels(const std::string& svg) {
  static const std::regex kPow(R"re(>10</tspan><tspan[^>]*dy="-[^"]*">-?[0-9]+</tspan>)re");
  return static_cast<int>(
      std::distance(std::sregex_iterator(svg.begin(), svg.end(), kPow), std::sregex_iterator()));
}

// Tick labels printed as fixed-point decimals ("0.0000010", "10.0000000"): what issue 17 saw.
inline bool HasFixedPointTicks(const std::string& svg) {
  static const std::regex kFixed(R"re(>\s*[0-9]+\.[0-9]{5,}\s*<)re");
  return std::regex_search(svg, kFixed);
}

}  // namespace lyapac::reports::test
