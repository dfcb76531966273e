// The attention factory and configuration validation.

#include <gtest/gtest.h>

#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "fovea/attention/attention.hpp"
#include "fovea/attention/background_attention.hpp"
#include "fovea/core/errors.hpp"

namespace fovea::attention {
namespace {

// Runs `f` and returns the field of the ConfigError it throws ("" when it does not throw).
std::string thrown_field(const std::function<void()>& f, std::string* message = nullptr) {
  try {
    f();
  } catch (const ConfigError& e) {
    if (message) *message = e.what();
    return e.field();
  }
  return "";
}

TEST(AttentionFactory, ListsBackgroundWithADescription) {
  const std::vector<AttentionAlgorithmInfo> algorithms = attention_algorithms();
  ASSERT_EQ(algorithms.size(), 1u);
  EXPECT_EQ(algorithms[0].name, "background");
  EXPECT_FALSE(algorithms[0].description.empty());
}

TEST(AttentionFactory, MakesTheBackgroundModel) {
  const std::unique_ptr<Attention> a = make_attention(AttentionConfig{});
  ASSERT_NE(a, nullptr);
  EXPECT_EQ(a->name(), "background");
  EXPECT_NE(dynamic_cast<BackgroundAttention*>(a.get()), nullptr);
  EXPECT_EQ(make_background_attention(BackgroundModelConfig{})->name(), "background");
}

TEST(AttentionFactory, UnknownNameIsRejectedListingTheValidOnes) {
  AttentionConfig c;
  c.algorithm = "optical-flow";
  std::string message;
  EXPECT_EQ(thrown_field([&] { make_attention(c); }, &message), "attention.algorithm");
  EXPECT_NE(message.find("optical-flow"), std::string::npos) << message;
  EXPECT_NE(message.find("\"background\""), std::string::npos) << message;
  EXPECT_EQ(thrown_field([&] { c.validate(); }), "attention.algorithm");
}

TEST(AttentionFactory, BadParameterIsRejectedByTheFactory) {
  AttentionConfig c;
  c.background.match_sigmas = 0.0;
  EXPECT_EQ(thrown_field([&] { make_attention(c); }), "attention.background.match_sigmas");
  EXPECT_EQ(thrown_field([&] { c.validate(); }), "attention.background.match_sigmas");
  EXPECT_EQ(thrown_field([&] { make_background_attention(c.background); }),
            "attention.background.match_sigmas");
}

TEST(BackgroundModelConfig, DefaultsAreValid) {
  EXPECT_NO_THROW(BackgroundModelConfig{}.validate());
  EXPECT_NO_THROW(AttentionConfig{}.validate());
}

struct BadValue {
  std::string field;
  std::function<void(BackgroundModelConfig&)> set;
};

TEST(BackgroundModelConfig, EveryOutOfRangeFieldIsNamed) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<BadValue> cases = {
      {"match_sigmas", [](auto& c) { c.match_sigmas = -1.0; }},
      {"match_sigmas", [&](auto& c) { c.match_sigmas = nan; }},
      {"min_sigma_m", [](auto& c) { c.min_sigma_m = 0.0; }},
      {"initial_sigma_m", [](auto& c) { c.initial_sigma_m = -0.1; }},
      {"history_frames", [](auto& c) { c.history_frames = 0.5; }},
      {"saliency_scale_sigmas", [](auto& c) { c.saliency_scale_sigmas = 0.0; }},
      {"odometry_tolerance_m", [](auto& c) { c.odometry_tolerance_m = -0.01; }},
      {"farther_rate", [](auto& c) { c.farther_rate = 0.0; }},
      {"farther_rate", [](auto& c) { c.farther_rate = 1.5; }},
      {"scene_motion_share", [](auto& c) { c.scene_motion_share = 0.0; }},
      {"scene_relearn_rate", [](auto& c) { c.scene_relearn_rate = 2.0; }},
      {"min_component_pixels", [](auto& c) { c.min_component_pixels = 0; }},
      {"max_component_share", [](auto& c) { c.max_component_share = 1.01; }},
      {"min_fill", [](auto& c) { c.min_fill = -0.1; }},
      {"fast_relearn_rate", [](auto& c) { c.fast_relearn_rate = 0.0; }},
      {"odometry_search_max_cols", [](auto& c) { c.odometry_search_max_cols = -1; }},
      {"odometry_search_max_cols", [](auto& c) { c.odometry_search_max_cols = 65; }},
      {"odometry_search_max_rows", [](auto& c) { c.odometry_search_max_rows = -1; }},
      {"odometry_search_max_rows", [](auto& c) { c.odometry_search_max_rows = 65; }},
      {"min_component_cols", [](auto& c) { c.min_component_cols = 0; }},
      {"min_component_rows", [](auto& c) { c.min_component_rows = 0; }},
  };
  for (const BadValue& bad : cases) {
    BackgroundModelConfig c;
    bad.set(c);
    std::string message;
    EXPECT_EQ(thrown_field([&] { c.validate(); }, &message), "attention.background." + bad.field);
    EXPECT_NE(message.find("allowed range"), std::string::npos) << message;
  }
}

TEST(BackgroundModelConfig, BoundariesAreAccepted) {
  BackgroundModelConfig c;
  c.history_frames = 1.0;
  c.odometry_tolerance_m = 0.0;
  c.farther_rate = 1.0;
  c.scene_motion_share = 1.0;
  c.min_component_pixels = 1;
  c.min_fill = 0.0;
  c.max_component_share = 1.0;
  c.odometry_search_max_cols = 0;
  c.odometry_search_max_rows = 64;
  c.min_component_cols = 1;
  c.min_component_rows = 1;
  EXPECT_NO_THROW(c.validate());
}

}  // namespace
}  // namespace fovea::attention
