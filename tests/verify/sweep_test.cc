// Sampling, threading and sharding: deterministic for a seed whatever the thread count, shards
// tile the index range and merge exactly; CSV round trip; Wilson intervals; Halton points.
#include "verify/sweep.h"

#include <gtest/gtest.h>

#include <string>

#include "scenarios/scenario.h"
#include "verify/sampling.h"

namespace lyapac::verify {
namespace {

struct Setup {
  scenarios::Scenario sc;
  lyapunov::DesignConstants c;
};

const Setup& Get() {
  static Setup s = [] {
    Setup x;
    x.sc = scenarios::LoadScenario(std::string(LYAPAC_SOURCE_DIR) + "/scenarios/paper-sim.yaml");
    ConstantsOptions o;
    o.jacobian_samples = 300;
    o.refine_starts = 1;
    o.fit_duration_s = 0.5;
    x.c = ComputeDesignConstants(x.sc, o);
    return x;
  }();
  return s;
}

SweepOptions Small() {
  SweepOptions o;
  o.samples_per_sampler = 60;
  o.lyapunov.horizon_steps = 5;
  return o;
}

bool SameRecords(const std::vector<SampleRecord>& a, const std::vector<SampleRecord>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    if (a[i].global_index != b[i].global_index || a[i].dL != b[i].dL ||
        a[i].bound21 != b[i].bound21 || a[i].margin != b[i].margin ||
        a[i].trace_residual != b[i].trace_residual) {
      return false;
    }
  }
  return true;
}

TEST(Sweep, SameResultsWhateverTheThreadCount) {
  SweepOptions o = Small();
  const auto one = RunSweep(Get().sc, Get().c, o);
  o.threads = 2;
  const auto two = RunSweep(Get().sc, Get().c, o);
  o.threads = 3;
  const auto three = RunSweep(Get().sc, Get().c, o);
  EXPECT_TRUE(SameRecords(one, two));
  EXPECT_TRUE(SameRecords(one, three));
  ASSERT_EQ(one.size(), 120u);
  EXPECT_EQ(one[0].sampler, static_cast<int>(SamplerKind::kUniform));
  EXPECT_EQ(one[60].sampler, static_cast<int>(SamplerKind::kHalton));
}

TEST(Sweep, ShardsTileAndMergeExactly) {
  SweepOptions o = Small();
  const auto whole = RunSweep(Get().sc, Get().c, o);
  std::vector<SampleRecord> merged;
  for (int i = 0; i < 7; ++i) {
    o.shard_index = i;
    o.shard_count = 7;
    // Through the CSV, as verify-merge reads it.
    std::string csv = SamplesCsvHeader();
    for (const auto& r : RunSweep(Get().sc, Get().c, o)) csv += SamplesCsvRow(r);
    const auto back = ParseSamplesCsv(csv);
    merged.insert(merged.end(), back.begin(), back.end());
  }
  EXPECT_TRUE(SameRecords(whole, merged));
  const auto s1 = Summarize(whole, o.samplers), s2 = Summarize(merged, o.samplers);
  ASSERT_EQ(s1.size(), 3u);
  for (size_t i = 0; i < s1.size(); ++i) EXPECT_EQ(ToJson(s1[i]).dump(), ToJson(s2[i]).dump());
}

TEST(Sweep, ShardRangeTiles) {
  for (std::int64_t total : {0, 1, 10, 1000003}) {
    std::int64_t prev = 0;
    for (int i = 0; i < 13; ++i) {
      std::int64_t b, e;
      ShardRange(total, i, 13, &b, &e);
      EXPECT_EQ(b, prev);
      prev = e;
    }
    EXPECT_EQ(prev, total);
  }
}

TEST(Sweep, InvalidOptionsNameTheField) {
  SweepOptions o = Small();
  o.shard_index = 3;
  o.shard_count = 3;
  try {
    RunSweep(Get().sc, Get().c, o);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("shard"), std::string::npos);
  }
}

TEST(Wilson, KnownIntervals) {
  // 0 of 10: [0, z²/(n + z²)] = [0, 0.2775]; 10 of 10: symmetric.
  const Fraction a = WilsonFraction(0, 10), b = WilsonFraction(10, 10);
  EXPECT_DOUBLE_EQ(a.lo, 0.0);
  EXPECT_NEAR(a.hi, 0.27753279, 1e-7);
  EXPECT_NEAR(b.lo, 1.0 - 0.27753279, 1e-7);
  const Fraction c = WilsonFraction(50, 100);
  EXPECT_NEAR(c.lo, 0.4038315, 1e-6);
  EXPECT_NEAR(c.hi, 0.5961685, 1e-6);
}

TEST(Sampling, HaltonAndBallAreCorrect) {
  EXPECT_DOUBLE_EQ(RadicalInverse(1, 2), 0.5);
  EXPECT_DOUBLE_EQ(RadicalInverse(6, 2), 0.375);
  EXPECT_NEAR(RadicalInverse(5, 3), 7.0 / 9.0, 1e-15);
  SamplingOptions so;
  so.error_radius_m = 0.7;
  VerifyState st;
  double max_e = 0.0;
  for (int i = 0; i < 2000; ++i) {
    DrawState(StateSpaceOf(Get().sc, "ac"), so,
              i % 2 ? SamplerKind::kHalton : SamplerKind::kUniform, i, &st);
    max_e = std::max(max_e, st.e.norm());
    for (int j = 0; j < 6; ++j) {
      ASSERT_GE(st.q[j], Get().sc.model.q_min_rad[j]);
      ASSERT_LE(st.q[j], Get().sc.model.q_max_rad[j]);
    }
    ASSERT_LE(st.critic.W_in.cwiseAbs().maxCoeff(), so.weight_half_width);
  }
  EXPECT_LE(max_e, 0.7);
  EXPECT_GT(max_e, 0.65);  // the ball is filled out to its radius
}

}  // namespace
}  // namespace lyapac::verify
