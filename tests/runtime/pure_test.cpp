// The pure parts of the runtime: duration statistics, endpoints, user-input validation.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "fovea/core/errors.hpp"
#include "fovea/core/units.hpp"
#include "fovea/runtime/endpoint.hpp"
#include "fovea/runtime/stats.hpp"
#include "fovea/runtime/user_input.hpp"

namespace fovea::runtime {
namespace {

TEST(RuntimeStats, NearestRankPercentiles) {
  // 1..200 ms shuffled: median = rank 100 -> 100, p99 = rank 198 -> 198, max 200.
  std::vector<double> v;
  for (int i = 200; i >= 1; --i) v.push_back(i);
  const DurationSummary s = summarize_durations(v);
  EXPECT_EQ(s.count, 200u);
  EXPECT_EQ(*s.median_ms, 100.0);
  EXPECT_EQ(*s.p99_ms, 198.0);
  EXPECT_EQ(*s.max_ms, 200.0);
  EXPECT_DOUBLE_EQ(*s.mean_ms, 100.5);
  const DurationSummary one = summarize_durations({7.5});
  EXPECT_EQ(*one.median_ms, 7.5);
  EXPECT_EQ(*one.p99_ms, 7.5);
  EXPECT_FALSE(summarize_durations({}).median_ms);
  EXPECT_EQ(format_summary(summarize_durations({})), "- (n = 0)");
}

TEST(RuntimeStats, RecorderKeepsTheNewestValues) {
  DurationRecorder r(4);
  for (int i = 1; i <= 10; ++i) r.record(i);
  EXPECT_EQ(r.count(), 10u);
  const DurationSummary s = r.summary();
  EXPECT_EQ(s.count, 4u);  // 7, 8, 9, 10
  EXPECT_EQ(*s.max_ms, 10.0);
  EXPECT_EQ(*s.median_ms, 8.0);
}

TEST(RuntimeEndpoint, ParsesAndRefuses) {
  const Endpoint e = parse_endpoint("127.0.0.1:7000", "--listen");
  EXPECT_EQ(e.host, "127.0.0.1");
  EXPECT_EQ(e.port, 7000);
  EXPECT_EQ(parse_endpoint("[::1]:0", "--listen").host, "::1");
  EXPECT_EQ(to_string(Endpoint{"::1", 5}), "[::1]:5");
  EXPECT_EQ(parse_endpoint("localhost:1", "--node").host, "localhost");
  for (const char* bad :
       {"127.0.0.1", ":80", "host:", "host:65536", "host:-1", "host:12x", "::1:80"}) {
    SCOPED_TRACE(bad);
    EXPECT_THROW(parse_endpoint(bad, "--listen"), ConfigError);
  }
  try {
    parse_endpoint("h:0", "--sensor", false);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "--sensor");
    EXPECT_NE(std::string(e.what()).find("[1, 65535]"), std::string::npos);
  }
}

protocol::UserInput input(protocol::UserInputKind kind) {
  protocol::UserInput in;
  in.request_id = 1;
  in.kind = kind;
  return in;
}

TEST(RuntimeSteering, AttentionParametersAreValidated) {
  const ScanGeometry g;
  SteeringSettings startup;
  auto in = input(protocol::UserInputKind::set_attention);
  in.algorithm = "background";
  in.parameters = {{"attention.background.match_sigmas", 2.5},
                   {"planner.wta.threshold", 0.4},
                   {"attention.background.motion_compensation", 1.0}};
  SteeringDecision d = decide_steering(startup, startup, in, g);
  ASSERT_TRUE(d.accepted) << d.reason;
  EXPECT_EQ(d.settings.attention.background.match_sigmas, 2.5);
  EXPECT_EQ(d.settings.planner.wta.threshold, 0.4);
  EXPECT_TRUE(d.settings.attention.background.motion_compensation);

  in.parameters = {{"planner.wta.threshold", 1.5}};  // (0, 1]
  d = decide_steering(startup, startup, in, g);
  EXPECT_FALSE(d.accepted);
  EXPECT_NE(d.reason.find("planner.wta.threshold"), std::string::npos) << d.reason;
  EXPECT_EQ(d.settings.planner.wta.threshold, startup.planner.wta.threshold);

  in.parameters = {{"attention.background.heuristics", 0.5}};
  d = decide_steering(startup, startup, in, g);
  EXPECT_FALSE(d.accepted);
  EXPECT_EQ(d.reason, "attention.background.heuristics must be 0 or 1");

  in.parameters = {{"attention.background.min_component_pixels", 2.5}};
  EXPECT_EQ(decide_steering(startup, startup, in, g).reason,
            "attention.background.min_component_pixels must be an integer");

  // Surface completion from the network: turned on with its parameters, or refused naming the
  // field when one is out of range (only checked when it is on).
  in.parameters = {{"attention.completion.enabled", 1.0},
                   {"attention.completion.max_slope", 0.5},
                   {"attention.completion.min_seed_rows", 3.0}};
  d = decide_steering(startup, startup, in, g);
  ASSERT_TRUE(d.accepted) << d.reason;
  EXPECT_TRUE(d.settings.attention.completion.enabled);
  EXPECT_EQ(d.settings.attention.completion.max_slope, 0.5);
  EXPECT_EQ(d.settings.attention.completion.min_seed_rows, 3);
  in.parameters = {{"attention.completion.enabled", 1.0},
                   {"attention.completion.max_range_spread_m", 0.0}};
  d = decide_steering(startup, startup, in, g);
  EXPECT_FALSE(d.accepted);
  EXPECT_NE(d.reason.find("attention.completion.max_range_spread_m"), std::string::npos)
      << d.reason;
  in.parameters = {{"attention.completion.column_pad", 1.5}};
  EXPECT_EQ(decide_steering(startup, startup, in, g).reason,
            "attention.completion.column_pad must be an integer");

  in.parameters = {};
  in.algorithm = "telepathy";
  d = decide_steering(startup, startup, in, g);
  EXPECT_FALSE(d.accepted);
  EXPECT_NE(d.reason.find("attention.algorithm"), std::string::npos) << d.reason;
  EXPECT_GE(steering_parameter_names().size(), 20u);
}

TEST(RuntimeSteering, SetParameterSetsOneFieldOrSaysWhyNot) {
  SteeringSettings s;
  EXPECT_EQ(set_parameter(s, "attention.background.min_component_pixels", 6.0), "");
  EXPECT_EQ(s.attention.background.min_component_pixels, 6);
  EXPECT_EQ(set_parameter(s, "planner.multi.min_outside_share", 0.02), "");
  EXPECT_EQ(s.planner.multi.min_outside_share, 0.02);
  EXPECT_EQ(set_parameter(s, "attention.background.heuristics", 0.0), "");
  EXPECT_FALSE(s.attention.background.heuristics);
  EXPECT_EQ(set_parameter(s, "attention.completion.enabled", 1.0), "");
  EXPECT_TRUE(s.attention.completion.enabled);
  EXPECT_EQ(set_parameter(s, "attention.completion.enabled", 0.5),
            "attention.completion.enabled must be 0 or 1");
  const SteeringSettings before = s;
  EXPECT_EQ(set_parameter(s, "attention.background.min_component_cols", 1.5),
            "attention.background.min_component_cols must be an integer");
  EXPECT_NE(set_parameter(s, "planner.wta.threshold", std::nan("")).find("not finite"),
            std::string::npos);
  EXPECT_NE(set_parameter(s, "no.such.name", 1.0).find("unknown parameter \"no.such.name\""),
            std::string::npos);
  EXPECT_EQ(s.attention.background.min_component_cols,
            before.attention.background.min_component_cols);
}

TEST(RuntimeSteering, TheDocsListIsTheParameterTables) {
  const auto path = std::filesystem::path(FOVEA_SOURCE_DIR) / "docs" / "protocol.md";
  std::ifstream in(path);
  ASSERT_TRUE(in) << path;
  std::stringstream text;
  text << in.rdbuf();
  const std::string doc = text.str();
  const std::string begin = "<!-- parameters: begin -->\n", end = "<!-- parameters: end -->";
  const auto b = doc.find(begin), e = doc.find(end);
  ASSERT_NE(b, std::string::npos);
  ASSERT_NE(e, std::string::npos);
  EXPECT_EQ(doc.substr(b + begin.size(), e - b - begin.size()), steering_parameters_markdown())
      << "docs/protocol.md's parameter list must be exactly this text";
  for (const std::string& name : steering_parameter_names()) {
    SteeringSettings s;
    EXPECT_NE(set_parameter(s, name, std::nan("")), "") << name;
  }
}

TEST(RuntimeSteering, BandsHeuristicsAndWithdraw) {
  const ScanGeometry g;  // 62.5 deg vertical field, 0.082 deg optical resolution
  SteeringSettings startup;
  auto band = input(protocol::UserInputKind::roi_band);
  band.band = {deg_to_rad(10.0), deg_to_rad(-5.0)};
  band.frames = 12;
  SteeringDecision d = decide_steering(startup, startup, band, g);
  ASSERT_TRUE(d.accepted) << d.reason;
  EXPECT_TRUE(d.settings.roi_active);
  EXPECT_EQ(d.settings.roi_frames, 12u);
  EXPECT_EQ(d.reason, "band +10.00..-5.00 deg for 12 uniform frames, from the next uniform frame");

  band.band = {deg_to_rad(32.0), deg_to_rad(0.0)};  // above +31.25
  EXPECT_NE(decide_steering(startup, startup, band, g).reason.find("leaves the vertical field"),
            std::string::npos);
  band.band = {deg_to_rad(1.05), deg_to_rad(1.0)};  // 0.05 deg < 0.082
  EXPECT_NE(decide_steering(startup, startup, band, g).reason.find("below the optical resolution"),
            std::string::npos);

  auto heur = input(protocol::UserInputKind::set_heuristics);
  heur.heuristics = false;
  d = decide_steering(d.settings, startup, heur, g);
  ASSERT_TRUE(d.accepted);
  EXPECT_FALSE(d.settings.attention.background.heuristics);

  const SteeringDecision w =
      decide_steering(d.settings, startup, input(protocol::UserInputKind::withdraw), g);
  EXPECT_TRUE(w.accepted);
  EXPECT_FALSE(w.settings.roi_active);
  EXPECT_TRUE(w.settings.attention.background.heuristics);
}

TEST(RuntimeSteering, BandsAreCheckedAgainstAnOffCentreField) {
  ScannerConfig c;
  c.el_center_deg = -20.0;  // the field is -51.25 .. +11.25 deg
  const ScanGeometry g(c);
  SteeringSettings startup;
  auto band = input(protocol::UserInputKind::roi_band);
  band.band = {deg_to_rad(-40.0), deg_to_rad(-50.0)};  // inside, though below -31.25
  const SteeringDecision d = decide_steering(startup, startup, band, g);
  EXPECT_TRUE(d.accepted) << d.reason;
  band.band = {deg_to_rad(20.0), deg_to_rad(10.0)};  // inside +-31.25, above +11.25
  const SteeringDecision above = decide_steering(startup, startup, band, g);
  EXPECT_FALSE(above.accepted);
  EXPECT_NE(above.reason.find("leaves the vertical field +11.25..-51.25 deg"), std::string::npos)
      << above.reason;
  band.band = {deg_to_rad(-50.0), deg_to_rad(-52.0)};  // below -51.25
  EXPECT_FALSE(decide_steering(startup, startup, band, g).accepted);
  // The plan of an accepted band is a valid plan of this geometry.
  EXPECT_FALSE(check_plan(roi_band_plan(d.settings.roi, g, 1, 0), g));
}

TEST(RuntimeSteering, BandPlanSpreadsTheLinesOverTheBand) {
  const ScanGeometry g;
  const MirrorPlan plan = roi_band_plan({deg_to_rad(10.0), deg_to_rad(0.0)}, g, 7, 40);
  EXPECT_EQ(plan.kind, FrameKind::zoomed);
  EXPECT_EQ(plan.sequence, 7u);
  EXPECT_EQ(plan.source_uniform_frame, 40);
  ASSERT_EQ(plan.elevation_rad.size(), 80u);
  // 80 lines at the centres of 80 equal cells of 10 deg: 10 - 0.0625 ... 0.0625 deg.
  EXPECT_NEAR(rad_to_deg(plan.elevation_rad.front()), 10.0 - 0.0625, 1e-9);
  EXPECT_NEAR(rad_to_deg(plan.elevation_rad.back()), 0.0625, 1e-9);
  EXPECT_FALSE(check_plan(plan, g));
}

}  // namespace
}  // namespace fovea::runtime
