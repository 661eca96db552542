#include "reports/verify_run.h"

#include <algorithm>
#include <cstdarg>
#include <cstdio>
#include <set>
#include <stdexcept>

#include "reports/progress.h"
#include "reports/run_directory.h"

namespace lyapac::reports {

namespace {

// printf into a string.
std::string Printf(const char* format, ...) {
  va_list args, copy;
  va_start(args, format);
  va_copy(copy, args);
  const int n = std::vsnprintf(nullptr, 0, format, copy);
  va_end(copy);
  std::string out(n > 0 ? static_cast<size_t>(n) : 0, '\0');
  if (n > 0) std::vsnprintf(out.data(), out.size() + 1, format, args);
  va_end(args);
  return out;
}

// The shards' verify.json files agree on configuration, constants and count, and are the
// shards 0..M-1 once each.
void CheckShardsMatch(const std::vector<std::string>& dirs,
                      const std::vector<nlohmann::json>& jsons) {
  const nlohmann::json& cfg_json = jsons.front().at("config");
  const int count = jsons.front().at("shard").at("count");
  std::set<int> seen;
  for (size_t i = 0; i < jsons.size(); ++i) {
    if (jsons[i].at("config") != cfg_json) {
      throw std::invalid_argument(
          "verify-merge: expected identical configurations, got a different one in '" + dirs[i] +
          "'");
    }
    if (jsons[i].at("constants") != jsons.front().at("constants")) {
      throw std::invalid_argument("verify-merge: design constants differ in '" + dirs[i] + "'");
    }
    if (jsons[i].at("shard").at("count") != count)
      throw std::invalid_argument("verify-merge: shard counts differ");
    if (!seen.insert(jsons[i].at("shard").at("index").get<int>()).second) {
      throw std::invalid_argument("verify-merge: shard " + jsons[i].at("shard").at("index").dump() +
                                  " given twice");
    }
  }
  if (static_cast<int>(seen.size()) != count) {
    throw std::invalid_argument("verify-merge: expected " + std::to_string(count) +
                                " shards, got " + std::to_string(seen.size()));
  }
}

// Every shard's samples.csv, in global-index order, checked to be samples 0..samples-1.
std::vector<verify::SampleRecord> MergeShardRecords(const std::vector<std::string>& dirs,
                                                    std::int64_t samples) {
  std::vector<verify::SampleRecord> records;
  for (const auto& d : dirs) {
    auto recs = verify::ParseSamplesCsv(ReadInputFile(d + "/samples.csv"));
    records.insert(records.end(), recs.begin(), recs.end());
  }
  std::sort(records.begin(), records.end(),
            [](const auto& x, const auto& y) { return x.global_index < y.global_index; });
  for (size_t i = 0; i < records.size(); ++i) {
    if (records[i].global_index != static_cast<std::int64_t>(i)) {
      throw std::invalid_argument("verify-merge: sample " + std::to_string(i) +
                                  " missing or duplicated");
    }
  }
  if (static_cast<std::int64_t>(records.size()) != samples) {
    throw std::invalid_argument("verify-merge: expected " + std::to_string(samples) +
                                " samples, got " + std::to_string(records.size()));
  }
  return records;
}

// The console lines on the design constants.
std::string ConstantsReport(const scenarios::Scenario& sc, const verify::VerifyRunConfig& cfg,
                            const verify::VerifyOutcome& o) {
  const auto& c = o.constants;
  std::string s =
      Printf("lyapac verify: %s, %lld samples, seed %llu, J(k) estimate '%s'\n", sc.name.c_str(),
             static_cast<long long>(o.records.size()), static_cast<unsigned long long>(cfg.seed),
             std::string(lyapunov::ToString(cfg.lyapunov.cost_to_go)).c_str());
  s += Printf(
      "  lambda_J = %.9g m/rad, K_J = %.6g, Gamma_min = %.12g, Gamma = %.12g, r_e = %.6g m, r_ue = "
      "%.6g rad/s\n",
      c.lambda_J, c.K_J, c.gamma_min, c.gamma, c.r_e, c.r_ue);
  s += Printf("  phi_cM = %.6g, eps_cM = %.6g (%s)\n", c.phi_cM, c.eps_cM,
              c.critic_bound_method.c_str());
  return s;
}

}  // namespace

void SetScenarioSubject(const scenarios::Scenario& scenario, verify::VerifyRunConfig* config) {
  config->scenario_controller = scenario.controller;
  config->certificate_region = scenario.certificate;
}

verify::VerifyOutcome RunVerifySweep(const scenarios::Scenario& sc,
                                     const verify::VerifyRunConfig& cfg, int threads,
                                     const ShardInfo& shard, bool show_progress) {
  verify::VerifyOutcome o;
  o.constants = verify::ComputeDesignConstants(sc, cfg.constants);
  verify::SweepOptions so = cfg.MakeSweepOptions(threads, shard.index, shard.count);
  // Progress on stderr (reports::Progress: a bar with rate and ETA on a terminal, periodic
  // lines otherwise).
  std::int64_t begin = 0, end = 0;
  verify::ShardRange(cfg.samples, shard.index, shard.count, &begin, &end);
  Progress progress(static_cast<double>(end - begin), show_progress);
  progress.Stage("verify sweep (samples)", static_cast<double>(end - begin));
  so.progress = [&progress](std::int64_t d, std::int64_t) {
    progress.Update(static_cast<double>(d));
  };
  o.records = verify::RunSweep(sc, o.constants, so, &o.sweep_seconds);
  progress.Finish();
  o.complete = shard.count == 1;
  return o;
}

nlohmann::json SweepTiming(const verify::VerifyOutcome& o, int threads, const std::string& shard) {
  return {{"threads", threads},
          {"shard", shard},
          {"sweep_s", o.sweep_seconds},
          {"samples", o.records.size()},
          {"samples_per_s", o.sweep_seconds > 0 ? o.records.size() / o.sweep_seconds : 0.0}};
}

std::string SweepThroughputLine(const verify::VerifyOutcome& o, int threads) {
  return Printf("  sweep: %zu samples in %.2f s = %.0f samples/s with %d thread(s)\n",
                o.records.size(), o.sweep_seconds,
                o.sweep_seconds > 0 ? o.records.size() / o.sweep_seconds : 0.0, threads);
}

MergedShards MergeVerifyShards(const std::vector<std::string>& dirs) {
  std::vector<nlohmann::json> jsons;
  for (const auto& d : dirs)
    jsons.push_back(nlohmann::json::parse(ReadInputFile(d + "/verify.json")));
  CheckShardsMatch(dirs, jsons);
  MergedShards m;
  m.config = verify::VerifyRunConfig::FromJson(jsons.front().at("config"));
  m.scenario = scenarios::LoadScenario(m.config.scenario_path, m.config.overrides);
  SetScenarioSubject(m.scenario, &m.config);
  m.outcome.constants = lyapunov::DesignConstantsFromJson(jsons.front().at("constants"));
  m.outcome.records = MergeShardRecords(dirs, m.config.samples);
  m.outcome.complete = true;
  return m;
}

std::string FinishVerifyRun(const std::string& out_dir, const scenarios::Scenario& sc,
                            const verify::VerifyRunConfig& cfg, verify::VerifyOutcome* o,
                            const ShardInfo& shard, nlohmann::json timing) {
  verify::Postprocess(sc, cfg, o);
  timing["postprocess_s"] = o->post_seconds;
  RunDirectory dir(out_dir);
  WriteVerifyRun(&dir, sc, cfg, *o, shard, timing);
  dir.Commit();
  std::string s = ConstantsReport(sc, cfg, *o);
  if (o->complete) {
    s += VerdictTable(*o);
  } else {
    s += Printf("  partial run (shard %d/%d): merge with `lyapac verify-merge`\n", shard.index,
                shard.count);
  }
  s += "  wrote " + out_dir + "/{verify.json,verify.md,samples.csv,...}\n";
  return s;
}

}  // namespace lyapac::reports
