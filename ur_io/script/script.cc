#include "ur_io/script/script.h"

#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace lyapac::ur_io::script {

namespace {

bool Fail(std::string* why, std::string msg) {
  if (why) *why = std::move(msg);
  return false;
}

// ---------------------------------------------------------------------------------------
// Formatting.

bool Append(std::string_view s, Line* out) {
  if (out->size + s.size() > out->data.size()) return false;
  for (char c : s) out->data[out->size++] = c;
  return true;
}

// The count of 1e-6 units in |v|, truncated toward zero, computed exactly: |v| = m · 2^e with
// an integer m < 2^53, so floor(m · 10^6 · 2^e) is integer arithmetic (m · 10^6 < 2^73 fits
// 128 bits). Rounding v · 1e6 in double instead loses the last unit for |v| ≳ 1e4 (16666.6
// came out as 16666.599999, 1.0000003e-6 below v): the decimal written is then off by more
// than the 6-decimal truncation it promises.
std::int64_t TruncatedMicroUnits(double v) {
  static_assert(kDecimals == 6, "the scale below must be 10^kDecimals");
  if (v == 0.0) return 0;
  int exp = 0;
  const double frac = std::frexp(std::abs(v), &exp);  // |v| = frac · 2^exp, frac in [0.5, 1)
  const auto m = static_cast<unsigned __int128>(std::ldexp(frac, 53));  // exact
  const int e = exp - 53;
  const unsigned __int128 scaled = m * 1000000u;
  unsigned __int128 n = 0;
  if (e >= 0) {
    n = scaled << e;  // |v| <= kMaxMagnitude < 2^20: e <= -33 here in practice
  } else if (e > -128) {
    n = scaled >> (-e);
  }
  return static_cast<std::int64_t>(n);
}

// Writes v with kDecimals digits, truncated toward zero from its exact binary value: the
// decimal never has a larger magnitude than v and is less than 1e-6 below it.
bool AppendNumber(double v, Line* out) {
  std::int64_t n = TruncatedMicroUnits(v);
  if (std::signbit(v) && n != 0) n = -n;
  char buf[40];
  char* p = buf;
  if (n < 0) {
    *p++ = '-';
    n = -n;
  }
  std::int64_t whole = n / 1000000;
  std::int64_t frac = n % 1000000;
  auto r = std::to_chars(p, buf + sizeof(buf), whole);
  p = r.ptr;
  *p++ = '.';
  for (std::int64_t div = 100000; div >= 1; div /= 10) {
    *p++ = static_cast<char>('0' + (frac / div) % 10);
  }
  return Append(std::string_view(buf, static_cast<std::size_t>(p - buf)), out);
}

bool CheckNumber(double v, std::string_view what, std::string* why) {
  if (!std::isfinite(v)) return Fail(why, std::string(what) + ": expected a finite number");
  if (std::abs(v) > kMaxMagnitude) {
    return Fail(why, std::string(what) + ": expected |value| <= 1e6, got " + std::to_string(v));
  }
  return true;
}

bool CheckPositive(double v, std::string_view what, std::string* why) {
  if (!CheckNumber(v, what, why)) return false;
  if (!(v > 0.0)) {
    return Fail(why, std::string(what) + ": expected a value > 0, got " + std::to_string(v));
  }
  return true;
}

bool CheckVector(const std::array<double, 6>& x, std::string_view what, std::string* why) {
  for (int i = 0; i < 6; ++i) {
    // Build the field name only on failure: the control tick formats without allocating.
    if (!std::isfinite(x[i]) || std::abs(x[i]) > kMaxMagnitude) {
      return CheckNumber(x[i], std::string(what) + "[" + std::to_string(i) + "]", why);
    }
  }
  return true;
}

bool AppendVector(const std::array<double, 6>& x, Line* out) {
  bool ok = Append("[", out);
  for (int i = 0; i < 6; ++i) {
    if (i) ok = ok && Append(",", out);
    ok = ok && AppendNumber(x[i], out);
  }
  return ok && Append("]", out);
}

bool Finish(bool ok, Line* out, std::string* why) {
  if (!ok || !Append(")\n", out)) {
    out->size = 0;
    return Fail(why, "urscript: formatted line exceeds its buffer");
  }
  return true;
}

// ---------------------------------------------------------------------------------------
// Parsing.

class Cursor {
 public:
  explicit Cursor(std::string_view s) : s_(s) {}
  void SkipSpace() {
    while (pos_ < s_.size() && (s_[pos_] == ' ' || s_[pos_] == '\t')) ++pos_;
  }
  bool AtEnd() const { return pos_ >= s_.size(); }
  bool Consume(char c) {
    SkipSpace();
    if (pos_ < s_.size() && s_[pos_] == c) {
      ++pos_;
      return true;
    }
    return false;
  }
  char Peek() {
    SkipSpace();
    return pos_ < s_.size() ? s_[pos_] : '\0';
  }
  std::string_view Identifier() {
    SkipSpace();
    std::size_t start = pos_;
    while (pos_ < s_.size() &&
           (std::isalnum(static_cast<unsigned char>(s_[pos_])) || s_[pos_] == '_')) {
      ++pos_;
    }
    return s_.substr(start, pos_ - start);
  }
  // [+-]?(digits[.digits*]|.digits)([eE][+-]?digits)? ; false without consuming otherwise.
  bool Number(double* v) {
    SkipSpace();
    std::size_t p = pos_;
    std::size_t start = p;
    bool neg = false;
    if (p < s_.size() && (s_[p] == '+' || s_[p] == '-')) {
      neg = s_[p] == '-';
      ++p;
    }
    std::size_t digits_start = p;
    std::size_t int_digits = 0, frac_digits = 0;
    while (p < s_.size() && std::isdigit(static_cast<unsigned char>(s_[p]))) ++p, ++int_digits;
    if (p < s_.size() && s_[p] == '.') {
      ++p;
      while (p < s_.size() && std::isdigit(static_cast<unsigned char>(s_[p]))) ++p, ++frac_digits;
    }
    if (int_digits + frac_digits == 0) return false;
    if (p < s_.size() && (s_[p] == 'e' || s_[p] == 'E')) {
      std::size_t q = p + 1;
      if (q < s_.size() && (s_[q] == '+' || s_[q] == '-')) ++q;
      std::size_t exp_start = q;
      while (q < s_.size() && std::isdigit(static_cast<unsigned char>(s_[q]))) ++q;
      if (q == exp_start) return false;
      p = q;
    }
    double x = 0.0;
    auto [end, ec] = std::from_chars(s_.data() + digits_start, s_.data() + p, x);
    if (ec != std::errc() || end != s_.data() + p || !std::isfinite(x)) return false;
    *v = neg ? -x : x;
    pos_ = p;
    (void)start;
    return true;
  }
  std::size_t pos() const { return pos_; }

 private:
  std::string_view s_;
  std::size_t pos_ = 0;
};

// Arguments: an optional leading 6-list, then scalars.
struct Args {
  bool has_list = false;
  std::array<double, 6> list{};
  std::array<double, 8> scalars{};
  int num_scalars = 0;
};

bool ParseArgs(Cursor* c, Args* args, std::string* why) {
  if (!c->Consume('(')) return Fail(why, "urscript: expected '(' after the command name");
  if (c->Consume(')')) return true;
  bool first = true;
  while (true) {
    if (first && c->Peek() == '[') {
      c->Consume('[');
      for (int i = 0; i < 6; ++i) {
        if (i && !c->Consume(',')) {
          return Fail(why, "urscript: list: expected 6 numbers, got " + std::to_string(i));
        }
        if (!c->Number(&args->list[i])) {
          return Fail(why, "urscript: list element " + std::to_string(i) +
                               ": expected a decimal number at column " +
                               std::to_string(c->pos() + 1));
        }
      }
      if (!c->Consume(']')) return Fail(why, "urscript: list: expected ']' after 6 numbers");
      args->has_list = true;
    } else {
      if (args->num_scalars == static_cast<int>(args->scalars.size())) {
        return Fail(why, "urscript: too many arguments");
      }
      if (!c->Number(&args->scalars[args->num_scalars])) {
        return Fail(why, "urscript: argument " +
                             std::to_string(args->num_scalars + (args->has_list ? 2 : 1)) +
                             ": expected a decimal number at column " +
                             std::to_string(c->pos() + 1));
      }
      ++args->num_scalars;
    }
    first = false;
    if (c->Consume(')')) return true;
    if (!c->Consume(',')) {
      return Fail(why, "urscript: expected ',' or ')' at column " + std::to_string(c->pos() + 1));
    }
  }
}

bool RequirePositive(double v, std::string_view name, std::string* why) {
  if (!(v > 0.0)) {
    return Fail(
        why, "urscript: " + std::string(name) + ": expected a value > 0, got " + std::to_string(v));
  }
  return true;
}

}  // namespace

std::string_view ToString(CommandKind v) {
  return common::NameOf<CommandKind>(kCommandKindNames, v);
}

CommandKind CommandKindFromString(std::string_view name) {
  return common::ValueOf<CommandKind>(kCommandKindNames, name, "urscript command");
}

namespace {

// The line's length and characters: printable ASCII and tabs only.
bool CheckLineText(std::string_view line, std::string* why) {
  if (line.size() > kMaxLineLength) {
    return Fail(why, "urscript: line of " + std::to_string(line.size()) +
                         " bytes exceeds the limit of " + std::to_string(kMaxLineLength));
  }
  for (char ch : line) {
    unsigned char u = static_cast<unsigned char>(ch);
    if (u < 0x20 && ch != '\t') return Fail(why, "urscript: control character in line");
    if (u >= 0x7f) return Fail(why, "urscript: non-ASCII byte in line");
  }
  return true;
}

bool KindOfName(std::string_view name, CommandKind* kind, std::string* why) {
  if (name == "speedj") {
    *kind = CommandKind::kSpeedj;
  } else if (name == "stopj") {
    *kind = CommandKind::kStopj;
  } else if (name == "servoj") {
    *kind = CommandKind::kServoj;
  } else if (name == "speedl") {
    *kind = CommandKind::kSpeedl;
  } else if (name == "stopl") {
    *kind = CommandKind::kStopl;
  } else {
    return Fail(why, "urscript: unsupported command '" + std::string(name) +
                         "' (supported: speedj, stopj, servoj, speedl, stopl)");
  }
  return true;
}

// speedj([qd x6], a[, t]) and speedl([xd x6], a[, t[, aRot]]).
bool FillSpeed(const Args& args, const std::string& n, Command* out, std::string* why) {
  const double* s = args.scalars.data();
  const int ns = args.num_scalars;
  int max_scalars = out->kind == CommandKind::kSpeedj ? 2 : 3;
  if (!args.has_list || ns < 1 || ns > max_scalars) {
    return Fail(why, "urscript: " + n + ": expected (" +
                         (out->kind == CommandKind::kSpeedj ? "[qd x6], a[, t]"
                                                            : "[xd x6], a[, t[, aRot]]") +
                         ")");
  }
  out->vec = args.list;
  out->a = s[0];
  if (!RequirePositive(out->a, n + " a", why)) return false;
  if (ns >= 2) {
    if (s[1] < 0.0)
      return Fail(why, "urscript: " + n + " t: expected >= 0, got " + std::to_string(s[1]));
    out->t = s[1];
    out->has_t = s[1] > 0.0;  // t = 0 means "no time limit", as SDU's script passes it
  }
  if (ns == 3) {
    if (!RequirePositive(s[2], n + " aRot", why)) return false;
    out->a_rot = s[2];
  }
  return true;
}

// stopj(a) and stopl(a[, aRot]).
bool FillStop(const Args& args, const std::string& n, Command* out, std::string* why) {
  const double* s = args.scalars.data();
  const int ns = args.num_scalars;
  int max_scalars = out->kind == CommandKind::kStopj ? 1 : 2;
  if (args.has_list || ns < 1 || ns > max_scalars) {
    return Fail(why, "urscript: " + n + ": expected (a" +
                         (out->kind == CommandKind::kStopl ? "[, aRot]" : "") + ")");
  }
  out->a = s[0];
  if (!RequirePositive(out->a, n + " a", why)) return false;
  if (ns == 2) {
    if (!RequirePositive(s[1], n + " aRot", why)) return false;
    out->a_rot = s[1];
  }
  return true;
}

// servoj([q x6][, a, v[, t[, lookahead_time[, gain]]]]).
bool FillServoj(const Args& args, Command* out, std::string* why) {
  const double* s = args.scalars.data();
  const int ns = args.num_scalars;
  if (!args.has_list || ns == 1 || ns > 5) {
    return Fail(why,
                "urscript: servoj: expected ([q x6][, a, v[, t[, lookahead_time[, "
                "gain]]]])");
  }
  out->vec = args.list;
  out->t = 0.002;  // the manual's default
  out->has_t = true;
  if (ns >= 2) {
    out->a = s[0];
    out->v = s[1];
  }
  if (ns >= 3) {
    out->t = s[2];
    if (!RequirePositive(out->t, "servoj t", why)) return false;
  }
  if (ns >= 4) out->lookahead_time_s = s[3];
  if (ns >= 5) out->gain = s[4];
  if (out->lookahead_time_s < 0.03 || out->lookahead_time_s > 0.2) {
    return Fail(why, "urscript: servoj lookahead_time: expected 0.03..0.2, got " +
                         std::to_string(out->lookahead_time_s));
  }
  if (out->gain < 100.0 || out->gain > 2000.0) {
    return Fail(why, "urscript: servoj gain: expected 100..2000, got " + std::to_string(out->gain));
  }
  return true;
}

}  // namespace

bool ParseLine(std::string_view line, Command* cmd, std::string* why) {
  if (!line.empty() && line.back() == '\n') line.remove_suffix(1);
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  if (!CheckLineText(line, why)) return false;
  Cursor c(line);
  std::string_view name = c.Identifier();
  if (name.empty()) return Fail(why, "urscript: expected a command name at column 1");
  Command out;
  if (!KindOfName(name, &out.kind, why)) return false;
  Args args;
  if (!ParseArgs(&c, &args, why)) return false;
  c.SkipSpace();
  if (!c.AtEnd()) {
    return Fail(why,
                "urscript: unexpected text after ')' at column " + std::to_string(c.pos() + 1));
  }
  const std::string n(name);
  bool ok = false;
  switch (out.kind) {
    case CommandKind::kSpeedj:
    case CommandKind::kSpeedl:
      ok = FillSpeed(args, n, &out, why);
      break;
    case CommandKind::kStopj:
    case CommandKind::kStopl:
      ok = FillStop(args, n, &out, why);
      break;
    case CommandKind::kServoj:
      ok = FillServoj(args, &out, why);
      break;
  }
  if (!ok) return false;
  *cmd = out;
  return true;
}

bool FormatSpeedj(const std::array<double, 6>& qd, double a, double t,
                  const std::array<double, 6>* qd_max, Line* out, std::string* why) {
  out->size = 0;
  if (!CheckVector(qd, "speedj qd", why) || !CheckPositive(a, "speedj a", why) ||
      !CheckPositive(t, "speedj t", why)) {
    return false;
  }
  if (qd_max) {
    for (int i = 0; i < 6; ++i) {
      if (std::abs(qd[i]) > (*qd_max)[i]) {
        return Fail(why, "speedj qd[" + std::to_string(i) + "]: |" + std::to_string(qd[i]) +
                             "| exceeds the joint speed limit " + std::to_string((*qd_max)[i]) +
                             " rad/s");
      }
    }
  }
  bool ok = Append("speedj(", out) && AppendVector(qd, out) && Append(",", out) &&
            AppendNumber(a, out) && Append(",", out) && AppendNumber(t, out);
  return Finish(ok, out, why);
}

bool FormatStopj(double a, Line* out, std::string* why) {
  out->size = 0;
  if (!CheckPositive(a, "stopj a", why)) return false;
  return Finish(Append("stopj(", out) && AppendNumber(a, out), out, why);
}

bool FormatServoj(const std::array<double, 6>& q, double t, double lookahead_time_s, double gain,
                  Line* out, std::string* why) {
  out->size = 0;
  if (!CheckVector(q, "servoj q", why) || !CheckPositive(t, "servoj t", why) ||
      !CheckPositive(lookahead_time_s, "servoj lookahead_time", why) ||
      !CheckPositive(gain, "servoj gain", why)) {
    return false;
  }
  bool ok = Append("servoj(", out) && AppendVector(q, out) && Append(",0.000000,0.000000,", out) &&
            AppendNumber(t, out) && Append(",", out) && AppendNumber(lookahead_time_s, out) &&
            Append(",", out) && AppendNumber(gain, out);
  return Finish(ok, out, why);
}

bool FormatSpeedl(const std::array<double, 6>& xd, double a, double t, Line* out,
                  std::string* why) {
  out->size = 0;
  if (!CheckVector(xd, "speedl xd", why) || !CheckPositive(a, "speedl a", why) ||
      !CheckPositive(t, "speedl t", why)) {
    return false;
  }
  bool ok = Append("speedl(", out) && AppendVector(xd, out) && Append(",", out) &&
            AppendNumber(a, out) && Append(",", out) && AppendNumber(t, out);
  return Finish(ok, out, why);
}

bool FormatStopl(double a, Line* out, std::string* why) {
  out->size = 0;
  if (!CheckPositive(a, "stopl a", why)) return false;
  return Finish(Append("stopl(", out) && AppendNumber(a, out), out, why);
}

}  // namespace lyapac::ur_io::script
