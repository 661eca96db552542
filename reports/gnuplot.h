#pragma once
/// Plots with gnuplot (Debian package gnuplot-nox): a script run in a working directory.

#include <filesystem>
#include <string>

namespace lyapac::reports {

/// Writes `name`.gp into dir and runs gnuplot on it there. Throws std::runtime_error with
/// gnuplot's messages when it fails or is missing.
void RunGnuplot(const std::filesystem::path& dir, const std::string& name,
                const std::string& script);

/// The PNG and SVG terminal lines used for every figure (same size, same font).
std::string PngTerminal(int width = 900, int height = 560);
std::string SvgTerminal(int width = 900, int height = 560);

/// Double-quoted, escaped string for a gnuplot script.
std::string GnuplotQuote(const std::string& s);

}  // namespace lyapac::reports
