// The attention factory and configuration validation.

#include <gtest/gtest.h>

#include <functional>
#include <limits>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "fovea/attention/attention.hpp"
#include "fovea/attention/background_attention.hpp"
#include "fovea/core/errors.hpp"
#include "../support/param_table_checks.hpp"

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

TEST(AttentionFactory, ListsEveryAlgorithmWithADescription) {
  const std::vector<AttentionAlgorithmInfo> algorithms = attention_algorithms();
  ASSERT_EQ(algorithms.size(), 4u);
  const char* names[] = {"background", "background-mc", "depth-edges", "normals"};
  for (std::size_t i = 0; i < algorithms.size(); ++i) {
    EXPECT_EQ(algorithms[i].name, names[i]);
    EXPECT_FALSE(algorithms[i].description.empty());
    AttentionConfig c;
    c.algorithm = names[i];
    EXPECT_EQ(make_attention(c)->name(), names[i]);
  }
}

TEST(AttentionFactory, BackgroundMcIsTheBackgroundModelWithCompensation) {
  AttentionConfig c;
  c.algorithm = "background-mc";
  const std::unique_ptr<Attention> a = make_attention(c);
  EXPECT_NE(dynamic_cast<BackgroundAttention*>(a.get()), nullptr);
  BackgroundModelConfig b;
  b.motion_compensation = true;
  EXPECT_EQ(make_background_attention(b)->name(), "background-mc");
  // "background" keeps the paper's algorithm: compensation off by default.
  EXPECT_FALSE(BackgroundModelConfig{}.motion_compensation);
  // Its parameters are the background section's.
  c.background.min_component_cols = 0;
  EXPECT_EQ(thrown_field([&] { make_attention(c); }), "attention.background.min_component_cols");
}

TEST(TaskAttentionConfig, EveryOutOfRangeFieldIsNamed) {
  const std::vector<std::pair<std::string, std::function<void(AttentionConfig&)>>> cases = {
      {"attention.depth_edges.min_excess", [](auto& c) { c.depth_edges.min_excess = -0.01; }},
      {"attention.depth_edges.full_excess", [](auto& c) { c.depth_edges.full_excess = 0.02; }},
      {"attention.normals.mode", [](auto& c) { c.normals.mode = "curvature"; }},
      {"attention.normals.max_relative_jump", [](auto& c) { c.normals.max_relative_jump = 0; }},
      {"attention.normals.crease_min_deg", [](auto& c) { c.normals.crease_min_deg = -1; }},
      {"attention.normals.crease_full_deg", [](auto& c) { c.normals.crease_full_deg = 25; }},
      {"attention.normals.horizontal_full_deg",
       [](auto& c) { c.normals.horizontal_full_deg = 91; }},
      {"attention.normals.horizontal_min_deg", [](auto& c) { c.normals.horizontal_min_deg = 95; }},
  };
  const std::map<std::string, std::string> algorithm_of = {{"depth_edges", "depth-edges"},
                                                           {"normals", "normals"}};
  for (const auto& [field, set] : cases) {
    AttentionConfig c;
    c.algorithm = algorithm_of.at(field.substr(10, field.find('.', 10) - 10));
    set(c);
    EXPECT_EQ(thrown_field([&] { c.validate(); }), field);
    EXPECT_EQ(thrown_field([&] { make_attention(c); }), field);
  }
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

TEST(BackgroundModelConfig, EveryTableRowIsValidatedAndSettable) {
  test::check_param_table(BackgroundModelConfig::params(), "attention.background.");
}

TEST(CompletionConfig, EveryTableRowIsValidatedAndSettable) {
  test::check_param_table(CompletionConfig::params(), "attention.completion.");
}

}  // namespace
}  // namespace fovea::attention
