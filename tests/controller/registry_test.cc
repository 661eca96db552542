// The registry of critic laws and controllers: names, order, help lists and factories.
#include "controller/registry.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "controller/trajectory.h"

namespace lyapac::controller {
namespace {

// The names the CLI, scenario files and reports have always used, in their order.
TEST(Registry, ListsTheControllersInTheirDocumentedOrder) {
  std::vector<std::string> names;
  for (const ControllerEntry& e : Controllers()) {
    names.push_back(e.name);
    EXPECT_FALSE(e.description.empty()) << e.name;
    EXPECT_TRUE(e.make) << e.name;
  }
  EXPECT_EQ(names, (std::vector<std::string>{"ac", "ac-lyapunov", "ac-gradient", "ac-combined",
                                             "ac-certified", "ac-certified-filter",
                                             "ac-certified-prior", "clik", "dls", "jt"}));
  EXPECT_EQ(ControllerNameList("|"),
            "ac|ac-lyapunov|ac-gradient|ac-combined|ac-certified|ac-certified-filter|"
            "ac-certified-prior|clik|dls|jt");
  EXPECT_EQ(ControllerNameList(",", /*with_aliases=*/false),
            "ac-lyapunov,ac-gradient,ac-combined,ac-certified,ac-certified-filter,"
            "ac-certified-prior,clik,dls,jt");
  EXPECT_EQ(FindController("pid"), nullptr);
  EXPECT_FALSE(ControllerLearns("pid"));
  EXPECT_TRUE(ControllerLearns("ac-gradient"));
  EXPECT_FALSE(ControllerLearns("dls"));
}

TEST(Registry, EachEntryBuildsWhatItDescribes) {
  const PlantSpec plant{ur::MakeUr10(), CommonOptions()};
  const ur::UrModel& model = plant.model;
  const CommonOptions& common = plant.common;
  ControllerOptions options;
  ActorCriticOptions& ac = options.Mutable<ActorCriticOptions>();
  ac.critic.law = CriticLaw::kGradient;  // what "ac" must keep
  const ControllerContext context{plant, options, 1};
  const auto ref = MakeTrajectory(TrajectoryOptions{});
  for (const ControllerEntry& e : Controllers()) {
    FeedForward ff(FeedForwardRule::kZero, model, *ref, common.sample_time_s, 10, Vector6d::Zero(),
                   common.pinv_rel_tol);
    const auto ctl = e.make(context, std::move(ff));
    ASSERT_NE(ctl, nullptr) << e.name;
    EXPECT_EQ(ctl->learns(), e.learns) << e.name;
    EXPECT_EQ(ctl->lyapunov_filter() != nullptr, e.filtered) << e.name;
    if (!e.learns) {
      EXPECT_EQ(ctl->name(), e.name);
      continue;
    }
    // ac-certified's critic always uses the combined law (controller/registry.cc).
    const CriticLaw expected = e.name == "ac"             ? ac.critic.law
                               : e.name == "ac-certified" ? CriticLaw::kCombined
                                                          : FindCriticLaw(e.name.substr(3))->law;
    EXPECT_EQ(ctl->critic_law()->law, expected) << e.name;
  }
}

// The scenario sections come from the controllers' rows, each once, in order of first listing;
// a ControllerOptions holds each at its defaults and copies deeply.
TEST(Registry, OptionsSectionsComeFromTheControllerRows) {
  std::vector<std::string> names;
  for (const OptionsSectionEntry& s : OptionsSections()) names.emplace_back(s.name);
  EXPECT_EQ(names, (std::vector<std::string>{"actor_critic", "ac_certified", "clik", "dls", "jt"}));
  ControllerOptions a;
  ASSERT_EQ(a.size(), names.size());
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a.name(i), names[i]);
  EXPECT_EQ(a.Get<ClikOptions>().gain_1_s, ClikOptions().gain_1_s);
  a.Mutable<ClikOptions>().gain_1_s = 7.0;
  const ControllerOptions b = a;
  a.Mutable<ClikOptions>().gain_1_s = 8.0;
  EXPECT_EQ(b.Get<ClikOptions>().gain_1_s, 7.0);
  EXPECT_NE(a.Find("dls"), nullptr);
  EXPECT_EQ(a.Find("pid"), nullptr);
  a.Mutable<DlsOptions>().damping_m = -1.0;
  try {
    a.Validate();
    ADD_FAILURE() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("dls.damping_m"), std::string::npos) << e.what();
  }
}

TEST(Registry, CriticLawNamesComeFromTheRegistry) {
  ASSERT_EQ(CriticLaws().size(), 3u);
  for (const CriticLawEntry& e : CriticLaws()) {
    EXPECT_EQ(ToString(e.law), e.name);
    EXPECT_EQ(CriticLawFromString(e.name), e.law);
    EXPECT_EQ(FindCriticLaw(e.law), &e);
    EXPECT_NE(FindController("ac-" + std::string(e.name)), nullptr) << e.name;
    EXPECT_FALSE(e.description.empty());
    EXPECT_NE(e.apply, nullptr);
  }
  EXPECT_EQ(FindCriticLaw(static_cast<CriticLaw>(99)), nullptr);
  EXPECT_EQ(ToString(static_cast<CriticLaw>(99)), "unknown");
  try {
    CriticLawFromString("dhp");
    ADD_FAILURE() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "critic_law: expected 'lyapunov', 'gradient' or 'combined', got 'dhp'");
  }
}

}  // namespace
}  // namespace lyapac::controller
