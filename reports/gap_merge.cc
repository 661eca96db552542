#include "reports/gap_merge.h"

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <map>
#include <stdexcept>
#include <utility>

#include "reports/provenance.h"
#include "reports/run_directory.h"
#include "verify/gap_shard.h"

namespace lyapac::reports {

using nlohmann::json;

namespace {

constexpr const char* kFormat = "lyapac-gap-shard";
constexpr int kVersion = 1;

std::string ShardName(int index, int count) {
  return std::to_string(index) + "/" + std::to_string(count);
}

// The first place where a and b differ, as "path (a vs b)"; "" when they are equal. Objects
// are compared key by key in key order, arrays element by element.
std::string FirstDifference(const json& a, const json& b, const std::string& path) {
  if (a.is_object() && b.is_object()) {
    for (const auto& [key, value] : a.items()) {
      const std::string p = path.empty() ? key : path + "." + key;
      if (!b.contains(key)) return p + " (present vs absent)";
      const std::string d = FirstDifference(value, b.at(key), p);
      if (!d.empty()) return d;
    }
    for (const auto& [key, value] : b.items()) {
      if (!a.contains(key)) return (path.empty() ? key : path + "." + key) + " (absent vs present)";
    }
    return "";
  }
  if (a.is_array() && b.is_array() && a.size() == b.size()) {
    for (size_t i = 0; i < a.size(); ++i) {
      const std::string d = FirstDifference(a[i], b[i], path + "[" + std::to_string(i) + "]");
      if (!d.empty()) return d;
    }
    return "";
  }
  if (a == b) return "";
  const std::string sa = a.dump(), sb = b.dump();
  const auto brief = [](const std::string& s) { return s.size() > 80 ? s.substr(0, 77) + "…" : s; };
  return path + " (" + brief(sa) + " vs " + brief(sb) + ")";
}

// One shard's file, read and checked for its format.
struct ShardFile {
  std::string dir;
  json j;
  int index = 0;
  int count = 1;
};

ShardFile ReadShardFile(const std::string& dir) {
  ShardFile f;
  f.dir = dir;
  const std::filesystem::path path = std::filesystem::path(dir) / kGapShardFile;
  try {
    f.j = json::parse(ReadInputFile(path));
    if (f.j.at("format") != kFormat || f.j.at("version") != kVersion) {
      throw std::invalid_argument("expected format " + std::string(kFormat) + " version " +
                                  std::to_string(kVersion) + ", got " + f.j.at("format").dump() +
                                  " version " + f.j.at("version").dump());
    }
    f.index = f.j.at("shard").at("index").get<int>();
    f.count = f.j.at("shard").at("count").get<int>();
    f.j.at("fingerprint");
    f.j.at("starts");
  } catch (const json::exception& e) {
    throw std::invalid_argument("gap-merge: '" + path.string() + "': " + e.what());
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("gap-merge: '" + path.string() + "': " + e.what());
  }
  return f;
}

// Same fingerprint and shard count everywhere; shards 0..M−1 once each. Returns the files in
// shard order.
std::vector<const ShardFile*> CheckCoverage(const std::vector<ShardFile>& files) {
  const ShardFile& first = files.front();
  for (const ShardFile& f : files) {
    const std::string d = FirstDifference(first.j.at("fingerprint"), f.j.at("fingerprint"), "");
    if (!d.empty()) {
      throw std::invalid_argument("gap-merge: '" + f.dir +
                                  "' was made with a different configuration than '" + first.dir +
                                  "': " + d);
    }
    if (f.count != first.count) {
      throw std::invalid_argument("gap-merge: shard counts differ: '" + first.dir + "' is shard " +
                                  ShardName(first.index, first.count) + ", '" + f.dir +
                                  "' is shard " + ShardName(f.index, f.count));
    }
  }
  std::vector<const ShardFile*> by_index(first.count, nullptr);
  for (const ShardFile& f : files) {
    if (f.index < 0 || f.index >= f.count) {
      throw std::invalid_argument("gap-merge: '" + f.dir + "' has a bad shard " +
                                  ShardName(f.index, f.count));
    }
    if (by_index[f.index]) {
      throw std::invalid_argument("gap-merge: shard " + ShardName(f.index, f.count) +
                                  " given twice ('" + by_index[f.index]->dir + "' and '" + f.dir +
                                  "')");
    }
    by_index[f.index] = &f;
  }
  for (int i = 0; i < first.count; ++i) {
    if (!by_index[i]) {
      std::string given;
      for (const ShardFile* f : by_index) {
        if (f)
          given +=
              (given.empty() ? "" : ", ") + ShardName(f->index, f->count) + " '" + f->dir + "'";
      }
      throw std::invalid_argument("gap-merge: shard " + ShardName(i, first.count) +
                                  " missing (given: " + given + ")");
    }
  }
  return by_index;
}

// The shard's solved starts: exactly the start set's indices it owns, under their names.
std::vector<verify::SolvedStart> ShardStarts(const ShardFile& f,
                                             const std::vector<std::string>& names) {
  const verify::StartShard shard{f.index, f.count};
  std::vector<int> expected;
  for (int i = 0; i < static_cast<int>(names.size()); ++i) {
    if (shard.Contains(i)) expected.push_back(i);
  }
  std::vector<verify::SolvedStart> out;
  for (const json& s : f.j.at("starts")) out.push_back(verify::SolvedStartFromJson(s));
  for (size_t k = 0; k < std::max(out.size(), expected.size()); ++k) {
    const int want = k < expected.size() ? expected[k] : -1;
    const int got = k < out.size() ? out[k].index : -1;
    if (want != got || (got >= 0 && out[k].outcome.name != names[got])) {
      const std::string what =
          want < 0 ? "an extra start " + std::to_string(got)
                   : "start " + std::to_string(want) + " '" + names[want] + "' missing";
      throw std::invalid_argument(
          "gap-merge: '" + f.dir + "' (shard " + ShardName(f.index, f.count) +
          ") does not hold its starts: " +
          (got >= 0 && want == got
               ? "start " + std::to_string(got) + " is named '" + out[k].outcome.name + "'"
               : what));
    }
  }
  return out;
}

// The scenario at the recorded path, unchanged since the shards were made.
scenarios::Scenario LoadRecordedScenario(const json& fp) {
  const json& sc = fp.at("scenario");
  const std::string path = sc.at("path").get<std::string>();
  scenarios::Scenario s =
      scenarios::LoadScenario(path, sc.at("overrides").get<std::vector<std::string>>());
  if (ScenarioHash(s) != sc.at("hash").get<std::string>()) {
    throw std::invalid_argument("gap-merge: the scenario '" + path +
                                "' changed since the shards were made (hash " + ScenarioHash(s) +
                                ", the shards' " + sc.at("hash").get<std::string>() + ")");
  }
  return s;
}

}  // namespace

std::string ScenarioHash(const scenarios::Scenario& scenario) {
  std::uint64_t h = 14695981039346656037ull;  // FNV-1a 64 offset basis
  for (const unsigned char c : scenarios::ToYaml(scenario)) {
    h ^= c;
    h *= 1099511628211ull;  // FNV prime
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

json GapFingerprint(const scenarios::Scenario& scenario, const GapScenarioSource& source,
                    const verify::GapOptions& options, const verify::GapShard& shard) {
  return {{"scenario",
           {{"name", scenario.name},
            {"path", source.path},
            {"overrides", source.overrides},
            {"hash", ScenarioHash(scenario)}}},
          {"options", verify::ToJson(options)},
          {"seed", shard.seed},
          {"starts", shard.start_names.size()},
          {"start_names", shard.start_names},
          {"git_revision", GitRevision()}};
}

json GapShardJson(const json& fingerprint, const verify::GapShard& shard, double wall_time_s) {
  json starts = json::array();
  for (const verify::SolvedStart& s : shard.solves.solved) starts.push_back(verify::ToJson(s));
  return {{"format", kFormat},
          {"version", kVersion},
          {"fingerprint", fingerprint},
          {"shard", {{"index", shard.shard.index}, {"count", shard.shard.count}}},
          {"threads", shard.solves.threads},
          {"wall_time_s", wall_time_s},
          {"starts", std::move(starts)}};
}

void WriteGapShard(const std::filesystem::path& out_dir, const json& shard_json) {
  RunDirectory dir(out_dir);
  dir.Write(kGapShardFile, shard_json.dump(1) + "\n");
  dir.Commit();
}

MergedGapShards ReadGapShards(const std::vector<std::string>& dirs) {
  if (dirs.empty()) throw std::invalid_argument("gap-merge: expected shard directories, got none");
  std::vector<ShardFile> files;
  for (const std::string& d : dirs) files.push_back(ReadShardFile(d));
  const std::vector<const ShardFile*> shards = CheckCoverage(files);
  const json& fp = shards.front()->j.at("fingerprint");
  MergedGapShards m;
  try {
    const std::string revision = fp.at("git_revision").get<std::string>();
    if (revision != GitRevision()) {
      throw std::invalid_argument("gap-merge: the shards were made by lyapac " + revision +
                                  ", this is " + GitRevision() +
                                  " (the merge reruns the controllers and the Ipopt check: "
                                  "expected the same build)");
    }
    const std::vector<std::string> names = fp.at("start_names").get<std::vector<std::string>>();
    m.bookkeeping = {{"count", shards.size()},
                     {"merged_from", json::array()},
                     {"threads", json::array()},
                     {"wall_time_s", json::array()}};
    for (const ShardFile* f : shards) {
      std::vector<verify::SolvedStart> starts = ShardStarts(*f, names);
      std::move(starts.begin(), starts.end(), std::back_inserter(m.solved));
      m.threads = std::max(m.threads, f->j.at("threads").get<int>());
      m.bookkeeping["merged_from"].push_back(f->dir);
      m.bookkeeping["threads"].push_back(f->j.at("threads"));
      m.bookkeeping["wall_time_s"].push_back(f->j.at("wall_time_s"));
    }
    std::sort(m.solved.begin(), m.solved.end(),
              [](const auto& a, const auto& b) { return a.index < b.index; });
    m.options = verify::GapOptionsFromJson(fp.at("options"));
    m.scenario = LoadRecordedScenario(fp);
  } catch (const json::exception& e) {
    throw std::invalid_argument("gap-merge: '" + shards.front()->dir + "': " + e.what());
  }
  return m;
}

verify::GapResult ConcludeMergedGap(MergedGapShards merged) {
  verify::GapResult r = verify::ConcludeOptimalityGap(merged.scenario, merged.options,
                                                      std::move(merged.solved), merged.threads);
  r.scenario_name = merged.scenario.name;
  return r;
}

}  // namespace lyapac::reports
