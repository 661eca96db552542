#include "verify/multi_start.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <limits>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <thread>

namespace lyapac::verify {

bool MultiStartOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& field, const std::string& expected, double got) {
    if (why) *why = field + ": expected " + expected + ", got " + std::to_string(got);
    return false;
  };
  if (perturbed_starts < 0) return fail("starts", "a count >= 0", perturbed_starts);
  if (!(perturbation_fraction > 0.0 && perturbation_fraction <= 1.0)) {
    return fail("perturbation_fraction", "a value in (0, 1]", perturbation_fraction);
  }
  if (threads < 0) return fail("threads", "a count >= 0 (0: the hardware's)", threads);
  if (!(cluster_cost_rel_tol >= 0.0) || !std::isfinite(cluster_cost_rel_tol)) {
    return fail("cluster_cost_rel_tol", "a finite value >= 0", cluster_cost_rel_tol);
  }
  if (!(cluster_q_tol_rad >= 0.0) || !std::isfinite(cluster_q_tol_rad)) {
    return fail("cluster_q_tol_rad", "a finite value >= 0", cluster_q_tol_rad);
  }
  return true;
}

namespace {

// SplitMix64: the perturbation streams, portable (std's distributions are not specified bit
// for bit across standard libraries).
std::uint64_t SplitMix(std::uint64_t* state) {
  std::uint64_t z = (*state += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}
double Uniform01(std::uint64_t* state) {
  return static_cast<double>(SplitMix(state) >> 11) * 0x1.0p-53;
}

Vector6d Clip(const solvers::TrackingProblem& p, const Vector6d& u) {
  if (!p.spec().enforce_speed_limits) return u;
  const Vector6d& m = p.spec().qd_max_rad_s;
  return u.cwiseMax(-m).cwiseMin(m);
}

// The rollout of u(0..n−1) followed, for k ≥ n, by the chase of path.
solvers::Trajectory ExtendByChase(const solvers::TrackingProblem& p,
                                  const std::vector<Vector6d>& prefix_u,
                                  const std::vector<Vector6d>& path) {
  const int N = p.horizon();
  const double T = p.sample_time_s();
  std::vector<Vector6d> u(N, Vector6d::Zero());
  Vector6d q = p.spec().q0;
  for (int k = 0; k < N; ++k) {
    u[k] = k < static_cast<int>(prefix_u.size()) ? Clip(p, prefix_u[k])
                                                 : Clip(p, Vector6d((path[k + 1] - q) / T));
    q += T * u[k];
  }
  return p.Rollout(u);
}

// The problem's first n steps (n ≤ N).
solvers::TrackingProblem Cut(const solvers::TrackingProblem& p, int n) {
  solvers::TrackingProblemSpec spec = p.spec();
  spec.x_d.resize(n + 1);
  spec.u_d.resize(n);
  if (spec.deadline_step > n) spec.deadline_step = 0;  // the cut ends before the deadline
  // Non-owning: the cut lives inside the caller's use of p.
  return solvers::TrackingProblem(std::shared_ptr<const solvers::TaskMap>(
                                      std::shared_ptr<const solvers::TaskMap>(), &p.task_map()),
                                  std::move(spec));
}

double MaxDistance(const solvers::Trajectory& a, const solvers::Trajectory& b) {
  double d = 0.0;
  const size_t n = std::min(a.q.size(), b.q.size());
  for (size_t k = 0; k < n; ++k) d = std::max(d, (a.q[k] - b.q[k]).cwiseAbs().maxCoeff());
  return a.q.size() == b.q.size() ? d : std::numeric_limits<double>::infinity();
}

constexpr const char* kContinuation = "continuation";

}  // namespace

solvers::Trajectory ChasePath(const solvers::TrackingProblem& problem,
                              const std::vector<Vector6d>& path) {
  if (static_cast<int>(path.size()) != problem.horizon() + 1) {
    throw std::invalid_argument("path: expected " + std::to_string(problem.horizon() + 1) +
                                " samples, got " + std::to_string(path.size()));
  }
  return ExtendByChase(problem, {}, path);
}

std::vector<NamedStart> BuildStarts(
    const solvers::TrackingProblem& problem, const std::vector<Vector6d>& reference_path,
    const std::vector<std::pair<std::string, std::vector<Vector6d>>>& branch_paths,
    const std::vector<NamedStart>& controller_runs, const MultiStartOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument(why);
  const int N = problem.horizon();
  const double T = problem.sample_time_s();
  std::vector<NamedStart> starts;
  starts.push_back({"zero", problem.ZeroControlGuess(), {}});
  starts.push_back({"ik-path", ChasePath(problem, reference_path), {}});
  for (const auto& [name, path] : branch_paths) {
    starts.push_back({"ik-branch:" + name, ChasePath(problem, path), {}});
  }
  for (const NamedStart& run : controller_runs) {
    NamedStart s{"controller:" + run.name, {}, run.failure};
    if (run.failure.empty()) {
      if (run.guess.horizon() != N) {
        throw std::invalid_argument("controller_runs[" + run.name + "]: expected " +
                                    std::to_string(N) + " controls, got " +
                                    std::to_string(run.guess.horizon()));
      }
      std::vector<Vector6d> u = run.guess.u;
      for (Vector6d& v : u) v = Clip(problem, v);
      s.guess = problem.Rollout(u);
    }
    starts.push_back(std::move(s));
  }
  // The deterministic starts that can be perturbed (those with a guess).
  std::vector<size_t> bases;
  for (size_t i = 0; i < starts.size(); ++i) {
    if (starts[i].failure.empty()) bases.push_back(i);
  }
  const Vector6d& qd_max = problem.spec().qd_max_rad_s;
  for (int i = 0; i < options.perturbed_starts; ++i) {
    const NamedStart& base = starts[bases[i % bases.size()]];
    std::uint64_t state =
        options.seed ^ (0xd1b54a32d192ed03ULL * static_cast<std::uint64_t>(i + 1));
    // Per joint: three components, amplitude weights summing to at most one.
    std::array<std::array<double, 3>, kNumJoints> amp{}, freq{}, phase{};
    for (int j = 0; j < kNumJoints; ++j) {
      double sum = 0.0;
      for (int c = 0; c < 3; ++c) sum += (amp[j][c] = Uniform01(&state));
      const double scale = options.perturbation_fraction * qd_max[j] * Uniform01(&state) /
                           std::max(sum, std::numeric_limits<double>::min());
      for (int c = 0; c < 3; ++c) {
        amp[j][c] *= scale;
        freq[j][c] = 0.05 + 0.95 * Uniform01(&state);
        phase[j][c] = 2.0 * std::numbers::pi * Uniform01(&state);
      }
    }
    std::vector<Vector6d> u = base.guess.u;
    for (int k = 0; k < N; ++k) {
      for (int j = 0; j < kNumJoints; ++j) {
        for (int c = 0; c < 3; ++c) {
          u[k][j] +=
              amp[j][c] * std::sin(2.0 * std::numbers::pi * freq[j][c] * k * T + phase[j][c]);
        }
      }
      u[k] = Clip(problem, u[k]);
    }
    starts.push_back(
        {"perturbed:" + std::to_string(i) + "(" + base.name + ")", problem.Rollout(u), {}});
  }
  return starts;
}

namespace {

// Horizon continuation: N/4 from zero, then N/2, then N, each warm-started from the previous
// solution extended by chasing q_r. Iterations and time are the three solves' sums.
solvers::Summary SolveContinuation(const solvers::TrackingProblem& problem,
                                   const std::vector<Vector6d>& reference_path,
                                   const StartSolver& solve, double* start_cost) {
  const int N = problem.horizon();
  std::vector<Vector6d> u;
  int iterations = 0;
  double time_s = 0.0;
  for (int m : {N / 4, N / 2}) {
    const solvers::TrackingProblem cut = Cut(problem, m);
    const std::vector<Vector6d> path(reference_path.begin(), reference_path.begin() + m + 1);
    const solvers::Trajectory guess =
        u.empty() ? cut.ZeroControlGuess() : ExtendByChase(cut, u, path);
    const solvers::Summary s = solve(cut, guess);
    iterations += s.iterations;
    time_s += s.solve_time_s;
    u = s.solution.u.empty() ? guess.u : s.solution.u;
  }
  const solvers::Trajectory guess = ExtendByChase(problem, u, reference_path);
  *start_cost = problem.Cost(guess);
  solvers::Summary s = solve(problem, guess);
  s.iterations += iterations;
  s.solve_time_s += time_s;
  return s;
}

// Start i's solve (i == starts.size(): the continuation) into *o and *summary; never throws.
void SolveStart(const solvers::TrackingProblem& problem,
                const std::vector<Vector6d>& reference_path, const std::vector<NamedStart>& starts,
                size_t i, const StartSolver& solve, StartOutcome* o, solvers::Summary* summary) {
  o->start_cost = std::numeric_limits<double>::quiet_NaN();
  o->cost = std::numeric_limits<double>::quiet_NaN();
  try {
    if (i < starts.size()) {
      o->name = starts[i].name;
      if (!starts[i].failure.empty()) {
        o->failure = starts[i].failure;
        return;
      }
      o->start_cost = problem.Cost(starts[i].guess);
      *summary = solve(problem, starts[i].guess);
    } else {
      o->name = kContinuation;
      *summary = SolveContinuation(problem, reference_path, solve, &o->start_cost);
    }
    o->status = summary->status;
    o->converged = summary->converged();
    o->cost = summary->cost;
    o->iterations = summary->iterations;
    o->solve_time_s = summary->solve_time_s;
    if (!o->converged) o->failure = summary->message;
  } catch (const std::exception& e) {
    o->failure = e.what();
    o->converged = false;
  }
}

// The clusters of the converged solves, in (cost, start index) order so that they do not
// depend on the scheduling; each optimum's cost is its first start's.
void Cluster(const solvers::TrackingProblem& problem, const MultiStartOptions& options,
             const std::function<std::string(const Vector6d&)>& branch_of,
             const std::vector<SolvedStart>& solved, MultiStartResult* r) {
  std::vector<size_t> order;
  for (size_t i = 0; i < r->starts.size(); ++i) {
    if (r->starts[i].converged && std::isfinite(r->starts[i].cost)) order.push_back(i);
  }
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return r->starts[a].cost < r->starts[b].cost; });
  r->converged = static_cast<int>(order.size());
  std::vector<size_t> representative;
  for (size_t i : order) {
    const solvers::Summary& s = solved[i].summary;
    int found = -1;
    for (size_t c = 0; c < representative.size() && found < 0; ++c) {
      const solvers::Summary& rep = solved[representative[c]].summary;
      const double scale = std::max(std::abs(rep.cost), 1.0);
      if (std::abs(s.cost - rep.cost) <= options.cluster_cost_rel_tol * scale &&
          MaxDistance(s.solution, rep.solution) <= options.cluster_q_tol_rad) {
        found = static_cast<int>(c);
      }
    }
    if (found < 0) {
      found = static_cast<int>(representative.size());
      representative.push_back(i);
      r->optima.emplace_back();
    }
    LocalOptimum& lo = r->optima[found];
    ++lo.count;
    if (lo.first_start_index < 0 || static_cast<int>(i) < lo.first_start_index) {
      lo.first_start_index = static_cast<int>(i);
      lo.first_start = r->starts[i].name;
    }
    r->starts[i].optimum = found;
  }
  const int N = problem.horizon();
  for (LocalOptimum& lo : r->optima) {
    const solvers::Summary& s = solved[lo.first_start_index].summary;
    lo.cost = s.cost;
    lo.q_final = s.solution.q.empty() ? Vector6d::Zero() : s.solution.q.back();
    lo.final_error_m = s.solution.q.empty() ? 0.0 : problem.Error(N, lo.q_final).norm();
    if (branch_of) lo.branch = branch_of(lo.q_final);
  }
}

// The options and the reference path are valid for the problem; throws otherwise.
void CheckInputs(const solvers::TrackingProblem& problem,
                 const std::vector<Vector6d>& reference_path, const MultiStartOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument(why);
  const int N = problem.horizon();
  if (static_cast<int>(reference_path.size()) != N + 1) {
    throw std::invalid_argument("reference_path: expected " + std::to_string(N + 1) +
                                " samples, got " + std::to_string(reference_path.size()));
  }
}

}  // namespace

bool StartShard::IsValid(std::string* why) const {
  if (count >= 1 && index >= 0 && index < count) return true;
  if (why) {
    *why = "shard: expected 0 <= i < M, got " + std::to_string(index) + "/" + std::to_string(count);
  }
  return false;
}

std::vector<std::string> MultiStartNames(const std::vector<NamedStart>& starts, int horizon,
                                         const MultiStartOptions& options) {
  std::vector<std::string> names;
  for (const NamedStart& s : starts) names.push_back(s.name);
  if (options.continuation && horizon >= 8) names.push_back(kContinuation);
  return names;
}

StartSolves SolveStarts(const solvers::TrackingProblem& problem,
                        const std::vector<Vector6d>& reference_path,
                        const std::vector<NamedStart>& starts, const StartSolver& solve,
                        bool parallel, const MultiStartOptions& options, StartShard shard) {
  CheckInputs(problem, reference_path, options);
  std::string why;
  if (!shard.IsValid(&why)) throw std::invalid_argument(why);
  const size_t n = MultiStartNames(starts, problem.horizon(), options).size();
  StartSolves out;
  for (size_t i = 0; i < n; ++i) {
    if (shard.Contains(static_cast<int>(i))) out.solved.push_back({static_cast<int>(i), {}, {}});
  }
  const size_t m = out.solved.size();
  int threads =
      options.threads > 0 ? options.threads : static_cast<int>(std::thread::hardware_concurrency());
  threads = std::clamp(threads, 1, static_cast<int>(std::max<size_t>(m, 1)));
  if (!parallel) threads = 1;
  out.threads = threads;
  std::atomic<size_t> next{0};
  auto worker = [&] {
    for (size_t j = next++; j < m; j = next++) {
      SolvedStart& s = out.solved[j];
      SolveStart(problem, reference_path, starts, static_cast<size_t>(s.index), solve, &s.outcome,
                 &s.summary);
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
  return out;
}

MultiStartResult ConcludeMultiStart(const solvers::TrackingProblem& problem,
                                    std::vector<SolvedStart> solved, int threads,
                                    const MultiStartOptions& options,
                                    const std::function<std::string(const Vector6d&)>& branch_of) {
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument(why);
  MultiStartResult r;
  r.options = options;
  r.threads = threads;
  for (size_t i = 0; i < solved.size(); ++i) {
    if (solved[i].index != static_cast<int>(i)) {
      throw std::invalid_argument("solved[" + std::to_string(i) + "]: expected start " +
                                  std::to_string(i) + ", got start " +
                                  std::to_string(solved[i].index));
    }
    r.starts.push_back(solved[i].outcome);
    r.starts.back().optimum = -1;
  }
  Cluster(problem, options, branch_of, solved, &r);
  if (!r.optima.empty()) {
    // The best known optimum's first start (its members differ by solver tolerance only).
    r.best = r.optima.front().first_start_index;
  } else {
    double lowest = std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < solved.size(); ++i) {
      if (std::isfinite(solved[i].summary.cost) && solved[i].summary.cost < lowest) {
        lowest = solved[i].summary.cost;
        r.best = static_cast<int>(i);
      }
    }
  }
  if (r.best >= 0) r.best_summary = std::move(solved[r.best].summary);
  return r;
}

MultiStartResult SolveMultiStart(const solvers::TrackingProblem& problem,
                                 const std::vector<Vector6d>& reference_path,
                                 const std::vector<NamedStart>& starts, const StartSolver& solve,
                                 bool parallel, const MultiStartOptions& options,
                                 const std::function<std::string(const Vector6d&)>& branch_of) {
  StartSolves s = SolveStarts(problem, reference_path, starts, solve, parallel, options);
  return ConcludeMultiStart(problem, std::move(s.solved), s.threads, options, branch_of);
}

}  // namespace lyapac::verify
