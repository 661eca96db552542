#include "reports/gnuplot.h"

#include <sys/wait.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace lyapac::reports {

std::string GnuplotQuote(const std::string& s) {
  std::string q = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') q += '\\';
    q += c;
  }
  return q + "\"";
}

std::string PngTerminal(int w, int h) {
  return "set terminal pngcairo size " + std::to_string(w) + "," + std::to_string(h) +
         " enhanced font 'DejaVu Sans,10'\n";
}

std::string SvgTerminal(int w, int h) {
  return "set terminal svg size " + std::to_string(w) + "," + std::to_string(h) +
         " enhanced font 'DejaVu Sans,10' background '#ffffff'\n";
}

void RunGnuplot(const std::filesystem::path& dir, const std::string& name,
                const std::string& script) {
  const auto gp = dir / (name + ".gp");
  {
    std::ofstream out(gp);
    out << script;
    if (!out) throw std::runtime_error("cannot write '" + gp.string() + "'");
  }
  const std::string cmd =
      "cd " + GnuplotQuote(dir.string()) + " && gnuplot " + GnuplotQuote(name + ".gp") + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) throw std::runtime_error("gnuplot: cannot start (install gnuplot-nox)");
  std::string output;
  char buf[1024];
  while (size_t n = fread(buf, 1, sizeof buf, p)) output.append(buf, n);
  const int st = pclose(p);
  if (!WIFEXITED(st) || WEXITSTATUS(st) != 0) {
    throw std::runtime_error("gnuplot failed on " + gp.string() + ": " + output);
  }
}

}  // namespace lyapac::reports
