#include "ur_sim/fault.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

namespace lyapac::ur_sim {

namespace {

[[noreturn]] void Bad(std::string_view item, const std::string& what) {
  // Built with append: GCC 12 warns (-Wrestrict, a known false positive) on literal + string.
  std::string msg = "--fault: '";
  msg.append(item).append("': ").append(what);
  throw std::invalid_argument(msg);
}

double ParseDuration(std::string_view text, std::string_view item, const char* what) {
  double scale = 1.0;
  std::string_view num = text;
  if (num.size() > 2 && num.substr(num.size() - 2) == "ms") {
    scale = 1e-3;
    num.remove_suffix(2);
  } else if (!num.empty() && num.back() == 's') {
    num.remove_suffix(1);
  }
  double v = 0.0;
  auto [p, ec] = std::from_chars(num.data(), num.data() + num.size(), v);
  if (num.empty() || ec != std::errc() || p != num.data() + num.size() || !std::isfinite(v) ||
      v < 0.0) {
    Bad(item, std::string(what) + ": expected a duration such as 2s or 20ms, got '" +
                  std::string(text) + "'");
  }
  return v * scale;
}

std::string FormatSeconds(double s) {
  char buf[64];
  if (s != 0.0 && s < 1.0) {
    std::snprintf(buf, sizeof(buf), "%gms", s * 1e3);
  } else {
    std::snprintf(buf, sizeof(buf), "%gs", s);
  }
  return buf;
}

}  // namespace

std::string_view ToString(FaultKind v) { return common::NameOf<FaultKind>(kFaultKindNames, v); }

FaultKind FaultKindFromString(std::string_view name) {
  return common::ValueOf<FaultKind>(kFaultKindNames, name, "--fault: kind");
}

std::string ToString(const Fault& fault) {
  std::string s(ToString(fault.kind));
  s.append("@").append(FormatSeconds(fault.at_s));
  switch (fault.kind) {
    case FaultKind::kStale:
      if (fault.duration_s > 0.0) s.append(":").append(FormatSeconds(fault.duration_s));
      break;
    case FaultKind::kDelay:
      s.append(":").append(FormatSeconds(fault.duration_s));
      break;
    case FaultKind::kLose:
      s.append(":").append(std::to_string(fault.count));
      break;
    case FaultKind::kSlider:
    case FaultKind::kReduced: {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%g", fault.fraction);
      s.append(":").append(buf);
      break;
    }
    default:
      break;
  }
  return s;
}

std::vector<Fault> ParseFaults(std::string_view spec) {
  std::vector<Fault> out;
  std::size_t start = 0;
  while (start <= spec.size()) {
    std::size_t comma = spec.find(',', start);
    std::string_view item = spec.substr(
        start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
    start = comma == std::string_view::npos ? spec.size() + 1 : comma + 1;
    if (item.empty()) {
      if (spec.empty()) break;
      Bad(item, "empty item");
    }
    std::size_t at = item.find('@');
    if (at == std::string_view::npos) Bad(item, "expected KIND@TIME[:ARG]");
    Fault f;
    f.kind = FaultKindFromString(item.substr(0, at));
    std::string_view rest = item.substr(at + 1);
    std::size_t colon = rest.find(':');
    std::string_view time = rest.substr(0, colon);
    std::string_view arg =
        colon == std::string_view::npos ? std::string_view() : rest.substr(colon + 1);
    f.at_s = ParseDuration(time, item, "time");
    bool has_arg = colon != std::string_view::npos;
    switch (f.kind) {
      case FaultKind::kDisconnect:
      case FaultKind::kProtectiveStop:
      case FaultKind::kProgramStop:
        if (has_arg) Bad(item, "takes no argument");
        break;
      case FaultKind::kSlider: {
        if (!has_arg) Bad(item, "expected slider@TIME:FRACTION, e.g. slider@1s:0.5");
        const std::string text(arg);
        char* end = nullptr;
        f.fraction = std::strtod(text.c_str(), &end);
        if (text.empty() || end != text.c_str() + text.size() || !(f.fraction >= 0.0) ||
            !(f.fraction <= 1.0)) {
          Bad(item, "fraction: expected a number in [0, 1], got '" + text + "'");
        }
        break;
      }
      case FaultKind::kReduced: {
        f.fraction = 0.5;
        if (!has_arg) break;
        const std::string text(arg);
        char* end = nullptr;
        f.fraction = std::strtod(text.c_str(), &end);
        if (text.empty() || end != text.c_str() + text.size() || !(f.fraction > 0.0) ||
            !(f.fraction <= 1.0)) {
          Bad(item, "scaling: expected a number in (0, 1], got '" + text + "'");
        }
        break;
      }
      case FaultKind::kStale:
        if (has_arg) f.duration_s = ParseDuration(arg, item, "duration");
        break;
      case FaultKind::kDelay:
        if (!has_arg) Bad(item, "expected delay@TIME:DURATION, e.g. delay@1s:20ms");
        f.duration_s = ParseDuration(arg, item, "duration");
        if (!(f.duration_s > 0.0)) Bad(item, "duration: expected > 0");
        break;
      case FaultKind::kLose: {
        if (!has_arg) Bad(item, "expected lose@TIME:COUNT, e.g. lose@1s:3");
        int n = 0;
        auto [p, ec] = std::from_chars(arg.data(), arg.data() + arg.size(), n);
        if (ec != std::errc() || p != arg.data() + arg.size() || n <= 0) {
          Bad(item, "count: expected a positive integer, got '" + std::string(arg) + "'");
        }
        f.count = n;
        break;
      }
    }
    out.push_back(f);
  }
  return out;
}

}  // namespace lyapac::ur_sim
