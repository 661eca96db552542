#include "verify/sweep.h"

#include <atomic>
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "controller/registry.h"

namespace lyapac::verify {

bool SweepOptions::IsValid(std::string* why) const {
  auto fail = [why](std::string m) {
    if (why) *why = std::move(m);
    return false;
  };
  if (samples_per_sampler < 0)
    return fail("samples: expected >= 0, got " + std::to_string(samples_per_sampler));
  if (samplers.empty()) return fail("sampler: expected at least one sampler");
  if (threads < 1 || threads > 1024)
    return fail("threads: expected 1..1024, got " + std::to_string(threads));
  if (shard_count < 1 || shard_index < 0 || shard_index >= shard_count) {
    return fail("shard: expected i/M with 0 <= i < M, got " + std::to_string(shard_index) + "/" +
                std::to_string(shard_count));
  }
  if (!sampling.IsValid(why)) return false;
  return lyapunov.IsValid(why);
}

SampleRecord MakeRecord(std::int64_t g, SamplerKind kind, std::int64_t index,
                        const LyapunovResult& r) {
  SampleRecord s;
  s.global_index = g;
  s.sampler = static_cast<int>(kind);
  s.index = index;
  s.ok = r.ok;
  s.failure = r.failure;
  s.e_norm = r.e_norm;
  s.ue_norm = r.ue_norm;
  s.J_norm = r.J_norm;
  s.G_minus_Gd_norm = r.G_minus_Gd_norm;
  s.ec_norm = r.ec_norm;
  s.dL = r.dL;
  s.dL_error = r.dL_error;
  s.dL_critic = r.dL_critic;
  s.dL_cost = r.dL_cost;
  s.bound21 = r.bound21;
  s.margin = r.margin;
  s.tolerance = r.tolerance;
  s.trace_residual = r.trace_residual;
  s.trace_scale = r.trace_scale;
  s.bound_holds = r.bound_holds;
  s.decreasing = r.decreasing;
  s.outside_uub = r.outside_uub;
  s.clamped = r.clamped;
  s.corrected_bound_holds = r.corrected_bound_holds;
  s.critic_flags = r.critic_flags;
  s.spot_checked = r.ground_truth_spot_checked;
  s.spot_rel_diff = r.ground_truth_spot_rel_diff;
  return s;
}

void ShardRange(std::int64_t total, int i, int M, std::int64_t* begin, std::int64_t* end) {
  // Integer split: shard i gets [⌊i·total/M⌋, ⌊(i+1)·total/M⌋); the shards tile [0, total).
  // With total = qM + r, ⌊total·i/M⌋ = q·i + ⌊r·i/M⌋ (no overflow for r·i < 2⁶³).
  const std::int64_t q = total / M, r = total % M;
  *begin = q * i + (r * i) / M;
  *end = q * (i + 1) + (r * (i + 1)) / M;
}

void StateOfRecord(const StateSpace& sc, const SweepOptions& o, const SampleRecord& r,
                   VerifyState* st) {
  DrawState(sc, o.sampling, static_cast<SamplerKind>(r.sampler),
            static_cast<std::uint64_t>(r.index), st);
}

namespace {

constexpr std::int64_t kChunk = 32;

// The shared state of a sweep's workers: the next chunk, the count done, the first error.
struct SweepWork {
  const StateSpace sc;
  const SweepOptions& o;
  std::int64_t begin, end, N;
  std::vector<SampleRecord>* records;
  std::atomic<std::int64_t> next, done{0};
  std::exception_ptr error = nullptr;
  std::mutex error_mutex{};

  // One worker: evaluates chunks of samples until none is left (or another worker failed).
  void Run(LyapunovEvaluator* ev) {
    try {
      VerifyState st;
      LyapunovResult r;
      for (;;) {
        const std::int64_t b = next.fetch_add(kChunk);
        if (b >= end) break;
        const std::int64_t e = std::min(end, b + kChunk);
        for (std::int64_t g = b; g < e; ++g) {
          const SamplerKind kind = o.samplers[static_cast<size_t>(g / N)];
          const std::int64_t idx = g % N;
          DrawState(sc, o.sampling, kind, static_cast<std::uint64_t>(idx), &st);
          ev->Evaluate(st, &r);
          (*records)[static_cast<size_t>(g - begin)] = MakeRecord(g, kind, idx, r);
        }
        done.fetch_add(e - b);
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(error_mutex);
      if (!error) error = std::current_exception();
      next.store(end);
    }
  }
};

// Runs one worker per evaluator, evals[0] on the calling thread (which also reports progress).
void RunWorkers(const std::vector<std::unique_ptr<LyapunovEvaluator>>& evals, SweepWork* w) {
  const SweepOptions& o = w->o;
  auto worker = [w](LyapunovEvaluator* ev) { w->Run(ev); };
  std::vector<std::thread> pool;
  for (int t = 1; t < o.threads; ++t) pool.emplace_back(worker, evals[t].get());
  const std::int64_t n = w->end - w->begin;
  if (o.progress) {
    // The calling thread reports progress and also works, in slices, so 1 thread means 1 core.
    std::thread main_worker(worker, evals[0].get());
    while (w->done.load() < n && !w->error) {
      o.progress(w->done.load(), n);
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
    main_worker.join();
    o.progress(w->done.load(), n);
  } else {
    worker(evals[0].get());
  }
  for (auto& t : pool) t.join();
}

}  // namespace

std::vector<SampleRecord> RunSweep(const controller::RunSpec& sc,
                                   const lyapunov::DesignConstants& c, const SweepOptions& o,
                                   double* seconds) {
  std::string why;
  if (!o.IsValid(&why)) throw std::invalid_argument(why);
  const std::int64_t N = o.samples_per_sampler;
  const std::int64_t total = N * static_cast<std::int64_t>(o.samplers.size());
  std::int64_t begin = 0, end = 0;
  ShardRange(total, o.shard_index, o.shard_count, &begin, &end);
  std::vector<SampleRecord> records(static_cast<size_t>(end - begin));
  // Fail on bad configuration before starting threads.
  LyapunovEvaluator probe(sc, c, o.lyapunov);
  SweepWork work{StateSpaceOf(sc, o.lyapunov.controller),
                 o,
                 begin,
                 end,
                 N,
                 &records,
                 {begin},
                 {0},
                 nullptr,
                 {}};
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<std::unique_ptr<LyapunovEvaluator>> evals;
  evals.push_back(std::make_unique<LyapunovEvaluator>(std::move(probe)));
  for (int t = 1; t < o.threads; ++t)
    evals.push_back(std::make_unique<LyapunovEvaluator>(sc, c, o.lyapunov));
  RunWorkers(evals, &work);
  if (work.error) std::rethrow_exception(work.error);
  if (seconds)
    *seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return records;
}

Fraction WilsonFraction(std::int64_t count, std::int64_t total) {
  Fraction f;
  f.count = count;
  f.total = total;
  if (total <= 0) return f;
  const double z = 1.959963984540054, n = static_cast<double>(total);
  const double p = static_cast<double>(count) / n;
  const double denom = 1.0 + z * z / n;
  const double centre = (p + z * z / (2.0 * n)) / denom;
  const double half = z * std::sqrt(p * (1.0 - p) / n + z * z / (4.0 * n * n)) / denom;
  f.value = p;
  f.lo = std::max(0.0, centre - half);
  f.hi = std::min(1.0, centre + half);
  return f;
}

nlohmann::json ToJson(const Fraction& f) {
  return {{"count", f.count},
          {"total", f.total},
          {"fraction", f.value},
          {"wilson95_lo", f.lo},
          {"wilson95_hi", f.hi}};
}

namespace {
bool LawInactive(const SampleRecord& r) { return r.G_minus_Gd_norm <= 1e-12; }
// The trace condition is met to first order by the minimum-norm weight step; the residual is
// the second-order part of λ̂'s change (input layer, sigmoid curvature), so it is judged
// relative to the condition's own size.
bool TraceOk(const SampleRecord& r) {
  return std::abs(r.trace_residual) <= 1e-6 * std::max(r.trace_scale, 1e-12);
}
}  // namespace

namespace {

// Counts and sums of one summary, in record order.
struct SummarySums {
  std::int64_t holds = 0, chold = 0, dec = 0, out_n = 0, out_dec = 0, inactive = 0, active = 0,
               trace_ok = 0, clamped = 0;
  double sdl = 0, sde = 0, sdc = 0, sdj = 0;
};

// The record's ground-truth spot check, if any.
void AccumulateSpotCheck(const SampleRecord& r, SweepSummary* s) {
  if (!r.spot_checked) return;
  ++s->spot_checks;
  if (std::isnan(r.spot_rel_diff)) {
    ++s->spot_check_ipopt_failures;
  } else if (r.spot_rel_diff > s->spot_max_rel_diff || s->spot_max_rel_diff_index < 0) {
    s->spot_max_rel_diff = r.spot_rel_diff;
    s->spot_max_rel_diff_index = r.global_index;
  }
}

// Adds one record of the summary's sampler.
void Accumulate(const SampleRecord& r, SweepSummary* s, SummarySums* t) {
  ++s->total;
  if (!r.ok) {
    ++s->failed_evaluations;
    ++s->failures[static_cast<size_t>(r.failure)];
    return;
  }
  ++s->evaluated;
  t->holds += r.bound_holds;
  t->chold += r.corrected_bound_holds;
  s->violations_explained_by_factor += !r.bound_holds && r.corrected_bound_holds;
  t->dec += r.decreasing;
  t->clamped += r.clamped;
  if (r.outside_uub) {
    ++t->out_n;
    t->out_dec += r.decreasing;
    if (r.dL > s->worst_dL_outside) {
      s->worst_dL_outside = r.dL;
      s->worst_dL_outside_index = r.global_index;
    }
  }
  if (LawInactive(r)) {
    ++t->inactive;
  } else {
    ++t->active;
    t->trace_ok += TraceOk(r);
    s->max_trace_rel_residual = std::max(
        s->max_trace_rel_residual, std::abs(r.trace_residual) / std::max(r.trace_scale, 1e-300));
  }
  if (r.margin > s->worst_margin) {
    s->worst_margin = r.margin;
    s->worst_margin_index = r.global_index;
  }
  AccumulateSpotCheck(r, s);
  t->sdl += r.dL;
  t->sde += r.dL_error;
  t->sdc += r.dL_critic;
  t->sdj += r.dL_cost;
}

// Fractions and means from the sums.
void FinishSummary(const SummarySums& t, SweepSummary* s) {
  const std::int64_t n = s->evaluated;
  s->bound_holds = WilsonFraction(t.holds, n);
  s->corrected_bound_holds = WilsonFraction(t.chold, n);
  s->decreasing = WilsonFraction(t.dec, n);
  s->outside_uub = t.out_n;
  s->decreasing_outside_uub = WilsonFraction(t.out_dec, t.out_n);
  s->law_inactive = WilsonFraction(t.inactive, n);
  s->trace_condition = WilsonFraction(t.trace_ok, t.active);
  s->clamped = WilsonFraction(t.clamped, n);
  if (n > 0) {
    s->mean_dL = t.sdl / n;
    s->mean_dL_error = t.sde / n;
    s->mean_dL_critic = t.sdc / n;
    s->mean_dL_cost = t.sdj / n;
  }
}

}  // namespace

std::vector<SweepSummary> Summarize(const std::vector<SampleRecord>& records,
                                    const std::vector<SamplerKind>& samplers) {
  std::vector<SweepSummary> out;
  std::vector<int> filters{-1};
  for (SamplerKind k : samplers) filters.push_back(static_cast<int>(k));
  for (int f : filters) {
    SweepSummary s;
    s.sampler = f < 0 ? "all" : std::string(ToString(static_cast<SamplerKind>(f)));
    SummarySums sums;
    for (const SampleRecord& r : records) {
      if (f >= 0 && r.sampler != f) continue;
      Accumulate(r, &s, &sums);
    }
    FinishSummary(sums, &s);
    out.push_back(s);
  }
  return out;
}

nlohmann::json ToJson(const SweepSummary& s) {
  nlohmann::json failures = nlohmann::json::object();
  for (int i = 1; i < kNumEvalFailures; ++i) {
    if (s.failures[i] > 0) {
      failures[std::string(ToString(static_cast<EvalFailure>(i)))] = s.failures[i];
    }
  }
  nlohmann::json j = {
      {"sampler", s.sampler},
      {"total", s.total},
      {"evaluated", s.evaluated},
      {"failed_evaluations", s.failed_evaluations},
      {"failures", failures},
      {"bound21_holds", ToJson(s.bound_holds)},
      {"corrected_bound21_holds_diagnostic", ToJson(s.corrected_bound_holds)},
      {"bound21_violations_explained_by_factor_2", s.violations_explained_by_factor},
      {"dL_negative", ToJson(s.decreasing)},
      {"outside_uub", s.outside_uub},
      {"dL_negative_outside_uub", ToJson(s.decreasing_outside_uub)},
      {"lyapunov_law_inactive", ToJson(s.law_inactive)},
      {"trace_condition_met_when_active", ToJson(s.trace_condition)},
      {"max_trace_relative_residual", s.max_trace_rel_residual},
      {"speed_clamped", ToJson(s.clamped)},
      {"worst_margin", s.worst_margin},
      {"worst_margin_global_index", s.worst_margin_index},
      {"worst_dL_outside_uub", s.worst_dL_outside},
      {"worst_dL_outside_uub_global_index", s.worst_dL_outside_index},
      {"mean_dL", s.mean_dL},
      {"mean_dL_error", s.mean_dL_error},
      {"mean_dL_critic", s.mean_dL_critic},
      {"mean_dL_cost", s.mean_dL_cost}};
  if (s.spot_checks > 0) {
    j["ground_truth_spot_checks"] = {{"checked", s.spot_checks},
                                     {"ipopt_failures", s.spot_check_ipopt_failures},
                                     {"max_rel_cost_diff", s.spot_max_rel_diff},
                                     {"max_rel_cost_diff_global_index", s.spot_max_rel_diff_index}};
  }
  return j;
}

std::string SamplesCsvHeader() {
  return "global_index,sampler,index,ok,e_norm,ue_norm,J_norm,G_minus_Gd_norm,ec_norm,dL,dL_error,"
         "dL_critic,dL_cost,bound21,margin,tolerance,trace_residual,trace_scale,bound_holds,"
         "dL_negative,outside_uub,clamped,corrected_bound_holds,critic_flags,failure,"
         "spot_rel_diff\n";
}

namespace {
// The spot_rel_diff column: empty when the state was not spot-checked, "nan" when Ipopt failed.
std::string SpotField(const SampleRecord& r) {
  if (!r.spot_checked) return "";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", r.spot_rel_diff);
  return buf;
}

// Reads the spot_rel_diff column (the text after the 25th comma), if present.
void ParseSpotField(const std::string& line, SampleRecord* r) {
  std::size_t pos = 0;
  for (int i = 0; i < 25 && pos != std::string::npos; ++i) {
    pos = line.find(',', pos);
    if (pos != std::string::npos) ++pos;
  }
  if (pos == std::string::npos || pos >= line.size() || line[pos] == '\r') return;
  r->spot_checked = true;
  r->spot_rel_diff = std::strtod(line.c_str() + pos, nullptr);
}
}  // namespace

std::string SamplesCsvRow(const SampleRecord& r) {
  char buf[1024];
  std::snprintf(buf, sizeof buf,
                "%" PRId64 ",%s,%" PRId64
                ",%d,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,"
                "%.17g,%d,%d,%d,%d,%d,%u,%s,%s\n",
                r.global_index, std::string(ToString(static_cast<SamplerKind>(r.sampler))).c_str(),
                r.index, r.ok ? 1 : 0, r.e_norm, r.ue_norm, r.J_norm, r.G_minus_Gd_norm, r.ec_norm,
                r.dL, r.dL_error, r.dL_critic, r.dL_cost, r.bound21, r.margin, r.tolerance,
                r.trace_residual, r.trace_scale, r.bound_holds ? 1 : 0, r.decreasing ? 1 : 0,
                r.outside_uub ? 1 : 0, r.clamped ? 1 : 0, r.corrected_bound_holds ? 1 : 0,
                r.critic_flags, std::string(ToString(r.failure)).c_str(), SpotField(r).c_str());
  return buf;
}

std::vector<SampleRecord> ParseSamplesCsv(const std::string& text) {
  std::vector<SampleRecord> out;
  std::istringstream in(text);
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (lineno == 1 || line.empty()) continue;  // header
    SampleRecord r;
    char sampler[32] = {0};
    int ok, bh, dec, out_u, cl, cb;
    unsigned flags;
    char failure[32] = "none";
    const int n = std::sscanf(
        line.c_str(),
        "%" SCNd64 ",%31[^,],%" SCNd64
        ",%d,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%d,%d,%d,%d,%d,%u,%31[^,\r\n]",
        &r.global_index, sampler, &r.index, &ok, &r.e_norm, &r.ue_norm, &r.J_norm,
        &r.G_minus_Gd_norm, &r.ec_norm, &r.dL, &r.dL_error, &r.dL_critic, &r.dL_cost, &r.bound21,
        &r.margin, &r.tolerance, &r.trace_residual, &r.trace_scale, &bh, &dec, &out_u, &cl, &cb,
        &flags, failure);
    // 24 fields: a run from before the failure column (its failures count as "none").
    if (n != 24 && n != 25) {
      throw std::invalid_argument("samples.csv line " + std::to_string(lineno) +
                                  ": expected 25 fields, got " + std::to_string(n));
    }
    r.failure = EvalFailure::kNone;
    bool known = n == 24;
    for (int i = 0; i < kNumEvalFailures; ++i) {
      if (ToString(static_cast<EvalFailure>(i)) == failure) {
        r.failure = static_cast<EvalFailure>(i);
        known = true;
      }
    }
    if (!known) {
      throw std::invalid_argument("samples.csv line " + std::to_string(lineno) +
                                  ": failure: unknown value '" + failure + "'");
    }
    r.sampler = static_cast<int>(SamplerKindFromString(sampler));
    r.ok = ok;
    r.bound_holds = bh;
    r.decreasing = dec;
    r.outside_uub = out_u;
    r.clamped = cl;
    r.corrected_bound_holds = cb;
    r.critic_flags = flags;
    ParseSpotField(line, &r);
    out.push_back(r);
  }
  return out;
}

}  // namespace lyapac::verify
