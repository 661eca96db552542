#include "certify/check_decrease.h"

#include <algorithm>
#include <cstdio>
#include <utility>
#include <vector>

#include "certify/check_boxes.h"

namespace lyapac::recheck {

namespace {

std::string Num(double x) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", x);
  return b;
}

}  // namespace

LemmaChecker::LemmaChecker(const LemmaNumbers& n)
    : T_(n.T),
      s_(n.s),
      G_(n.G_max),
      sqrt_lmin_(Sqrt(Mi(n.lambda_min_lower))),
      qd_min_(n.qd_min),
      c2_(Mi(2.0) * Mi(n.c_f)),
      root_(Sqrt(Mi(1.0) - Mi(n.alpha))),
      b_(n.b_floor),
      keep_(Mi(1.0) - Mi(n.margin_rel)),
      m_abs_(n.margin_abs),
      m_act_(n.margin_actuator),
      excess_(n.excess_upper),
      delta_(n.decrease_step),
      y_rho_(n.y_rho),
      capped_(n.decrease_step > 0.0) {}

std::string LemmaChecker::FeasibleOn(const Mi& Y, double kappa, bool* final) const {
  *final = false;
  const Mi k(kappa), one_minus_k = Mi(1.0) - Mi(kappa);
  // ‖u_c‖ ≤ ‖J⁺‖ ‖G + κe‖/T ≤ (G_max + κ‖e‖)/(T s), ‖e‖ ≤ y/√λ_min; increasing in y.
  const Mi U = (G_ + k * (Mi(Y.hi()) / sqrt_lmin_)) / (T_ * s_);
  if (!(U.hi() <= qd_min_.lo())) {
    *final = true;  // at y = y_hi itself
    return "U = " + Num(U.hi()) + " > qd_min = " + Num(qd_min_.lo()) + " (the limits)";
  }
  Mi b = Max(root_ * Y, b_);
  if (capped_) b = Max(b, Y - delta_);
  const Mi beta = b * keep_ - m_abs_ - m_act_;
  if (!beta.positive()) return "β ≤ 0: the lemma is void";
  // β − (1 − κ)y, each argument of the max with one occurrence of y.
  Mi gap = Max((root_ * keep_ - one_minus_k) * Y, b_ * keep_ - one_minus_k * Y);
  if (capped_) gap = Max(gap, (keep_ - one_minus_k) * Y - delta_ * keep_);
  const Mi m = gap - m_abs_ - m_act_;
  if (!m.positive()) return "β − (1 − κ)y = " + Num(m.lo()) + " ≤ 0: ‖Au_c − d‖ ≥ β";
  const Mi lhs = c2_ * beta * Sqr(Mi(U.hi()));
  const Mi rhs = m * (beta + one_minus_k * Y);
  if (!(lhs.hi() < rhs.lo())) {
    return "2c_fβU² = " + Num(lhs.hi()) + " ≥ (β − (1 − κ)y)(β + (1 − κ)y) = " + Num(rhs.lo());
  }
  return "";
}

std::string LemmaChecker::Feasible(double lo, double hi, double kappa, long long* pieces) const {
  if (!(kappa > 0.0 && kappa <= 1.0)) return "κ = " + Num(kappa) + " is not in (0, 1]";
  std::vector<std::pair<Mi, int>> stack{{Mi(lo, hi), 0}};
  while (!stack.empty()) {
    auto [Y, depth] = std::move(stack.back());
    stack.pop_back();
    ++*pieces;
    bool final = false;
    const std::string why = FeasibleOn(Y, kappa, &final);
    if (why.empty()) continue;
    const std::string where = " on y ∈ [" + Num(Y.lo()) + ", " + Num(Y.hi()) + "]";
    const double a = Y.lo(), b = Y.hi(), cut = CutPoint(a, b);
    if (final || depth >= max_depth || !(a < cut && cut < b)) return why + where;
    // At the interval's midpoint first: a failure at a point is final.
    bool point_final = false;
    const std::string at_point = FeasibleOn(Mi(cut), kappa, &point_final);
    if (!at_point.empty()) return at_point + " at y = " + Num(cut);
    stack.push_back({Mi(cut, b), depth + 1});
    stack.push_back({Mi(a, cut), depth + 1});
  }
  return "";
}

std::string LemmaChecker::Decreases(double lo, double hi) const {
  if (hi < y_rho_) return "";
  const double from = std::max(lo, y_rho_);
  const Mi Y(from, hi);
  // β(y) − y + X; each argument of the max has one occurrence of y: the interval is its range.
  Mi arg = Max((root_ * keep_ - Mi(1.0)) * Y, b_ * keep_ - Y);
  if (capped_) arg = Max(arg, (keep_ - Mi(1.0)) * Y - delta_ * keep_);
  const Mi D = arg - m_abs_ + excess_;
  if (D.negative()) return "";
  return "D(y) − y = β + (c_true − c_f)⁺U_box² − y = " + Num(D.hi()) + " ≥ 0 on y ∈ [" + Num(from) +
         ", " + Num(hi) + "]";
}

}  // namespace lyapac::recheck
