#include "fovea/viewer/loop_view.hpp"

#include <gtest/gtest.h>

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>

#include <chrono>
#include <cmath>
#include <thread>

#include "fovea/core/errors.hpp"
#include "fovea/core/units.hpp"
#include "fovea/loop/foveation_loop.hpp"
#include "fovea/loop/source.hpp"

namespace fovea::viewer {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace websocket = beast::websocket;
using namespace std::chrono_literals;

loop::FoveationLoop make_loop() {
  const loop::SourceSpec spec = loop::resolve_source("robot-crossing");
  return loop::FoveationLoop(loop::make_source(spec), loop::LoopConfig{});
}

TEST(ApplyControl, AppliesOnlyTheFieldsGivenAndSaysWhetherAttentionRestarts) {
  const loop::LoopConfig base;
  Control c;
  c.threshold = 0.45;
  c.margin_deg = 1.5;
  AppliedControl a = apply_control(c, base.attention, base.planner);
  EXPECT_DOUBLE_EQ(a.planner.wta.threshold, 0.45);
  EXPECT_DOUBLE_EQ(a.planner.wta.margin_deg, 1.5);
  EXPECT_DOUBLE_EQ(a.planner.wta.row_filter_sigma_deg, base.planner.wta.row_filter_sigma_deg);
  EXPECT_FALSE(a.attention_changed);
  c = {};
  c.heuristics = false;
  a = apply_control(c, base.attention, base.planner);
  EXPECT_FALSE(a.attention.background.heuristics);
  EXPECT_TRUE(a.attention_changed);
}

TEST(ApplyControl, BadValuesThrowNamingTheField) {
  const loop::LoopConfig base;
  Control c;
  c.threshold = 2.0;
  try {
    apply_control(c, base.attention, base.planner);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "planner.wta.threshold");
  }
  c = {};
  c.attention = "telepathy";
  try {
    apply_control(c, base.attention, base.planner);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "attention.algorithm");
  }
}

TEST(FoveationLoopReconfigure, TakesEffectOnTheNextStepAndRefusesBadConfigs) {
  loop::FoveationLoop fl = make_loop();
  planner::PlannerConfig p;
  p.wta.threshold = 0.6;
  fl.reconfigure_planner(p);
  EXPECT_DOUBLE_EQ(fl.config().planner.wta.threshold, 0.6);
  attention::AttentionConfig a;
  a.background.heuristics = false;
  fl.reconfigure(a, p);
  EXPECT_FALSE(fl.config().attention.background.heuristics);
  p.wta.threshold = 0.0;  // outside (0, 1]
  EXPECT_THROW(fl.reconfigure(a, p), ConfigError);
  EXPECT_DOUBLE_EQ(fl.config().planner.wta.threshold, 0.6);  // unchanged
  const loop::StepResult step = fl.step();
  ASSERT_TRUE(step.plan);
  EXPECT_TRUE(step.plan->error.empty());
}

TEST(SnapshotBuilder, FoldsUniformAndZoomedStepsIn) {
  loop::FoveationLoop fl = make_loop();
  SnapshotBuilder builder("robot-crossing", fl.geometry(), 20.0, 3);
  const loop::StepResult u = fl.step();  // frame 0, uniform
  builder.add(u);
  const loop::StepResult z = fl.step();  // frame 1, zoomed
  eval::IncreaseScores inc;
  inc.achieved = 2.5;
  inc.maximum = 4.0;
  builder.add(z, inc);
  const Snapshot s = builder.snapshot();

  ASSERT_TRUE(s.uniform);
  ASSERT_TRUE(s.zoomed);
  EXPECT_EQ(s.uniform->number, 0u);
  EXPECT_EQ(s.zoomed->number, 1u);
  EXPECT_EQ(s.latest_frame, 1u);
  EXPECT_EQ(s.uniform->range.width, u.frame.width());
  EXPECT_EQ(s.uniform->range.height, u.frame.height());
  EXPECT_EQ(s.saliency.width, u.frame.width());
  EXPECT_EQ(s.plan_elevation_rad.size(), static_cast<std::size_t>(fl.geometry().lines_per_frame()));
  EXPECT_EQ(s.uniform->row_elevation_rad.size(), static_cast<std::size_t>(u.frame.height()));
  EXPECT_EQ(s.uniform->truth.data.size(), u.frame.truth.total());
  EXPECT_EQ(s.plan_target, u.plan_target);
  // One pixel, by hand: level 1 + round(254 * r / scale) where valid.
  const double scale = s.uniform->range_scale_m;
  EXPECT_GE(scale, 1.0);
  EXPECT_LE(scale, 20.0);
  for (int r = 0; r < u.frame.height(); r += 17) {
    for (int c = 0; c < u.frame.width(); c += 31) {
      const std::uint8_t got =
          s.uniform->range.data[static_cast<std::size_t>(r * u.frame.width() + c)];
      if (!u.frame.valid(r, c)) {
        EXPECT_EQ(got, 0);
      } else {
        const double want = 1 + std::min(254.0, std::round(254.0 * u.frame.range_m(r, c) / scale));
        EXPECT_NEAR(got, want, 1.0) << r << "," << c;  // rounding of the halfway case only
      }
    }
  }
  // Zoomed frame: drawn on the uniform frame's colour scale, with its increase.
  EXPECT_DOUBLE_EQ(s.zoomed->range_scale_m, scale);
  EXPECT_DOUBLE_EQ(*s.increase_achieved, 2.5);
  EXPECT_DOUBLE_EQ(*s.increase_maximum, 4.0);
  // Histories: one point per step; attention only on the uniform frame.
  ASSERT_EQ(s.history.size(), 2u);
  EXPECT_EQ(s.history.frame, (std::vector<float>{0.0f, 1.0f}));
  EXPECT_TRUE(std::isnan(s.history.achieved[0]));
  EXPECT_FLOAT_EQ(s.history.achieved[1], 2.5f);
  EXPECT_FLOAT_EQ(s.history.attention_ms[0], static_cast<float>(u.times.attention_ms));
  EXPECT_TRUE(std::isnan(s.history.attention_ms[1]));
  ASSERT_EQ(s.stages.size(), 4u);
  EXPECT_EQ(s.stages[1].name, "receiver");
  EXPECT_DOUBLE_EQ(s.stages[1].budget_ms, 40.0);
  EXPECT_DOUBLE_EQ(s.stages[2].budget_ms, 50.0);
  ASSERT_FALSE(s.counters.empty());
  EXPECT_EQ(s.counters[0].name, "frames");
  EXPECT_EQ(s.counters[0].value, 2u);
  // It survives the wire.
  const auto back = decode_snapshot(encode_snapshot(s));
  ASSERT_TRUE(back);
  EXPECT_EQ(back->uniform, s.uniform);
  EXPECT_EQ(back->saliency, s.saliency);
}

TEST(SnapshotBuilder, CarriesAnOffCentreFieldAndItsAbsoluteElevations) {
  // street-traffic's scanner looks 5 deg down: its field is -25..+15 deg.
  const loop::SourceSpec spec = loop::resolve_source("street-traffic");
  loop::FoveationLoop fl(loop::make_source(spec), loop::LoopConfig{});
  ASSERT_NEAR(rad_to_deg(fl.geometry().el_center_rad()), -5.0, 1e-12);
  SnapshotBuilder builder("street-traffic", fl.geometry(), 60.0, 8);
  builder.add(fl.step());  // frame 0, uniform
  const Snapshot s = builder.snapshot();
  EXPECT_DOUBLE_EQ(s.el_center_rad, fl.geometry().el_center_rad());
  EXPECT_DOUBLE_EQ(s.az_center_rad, fl.geometry().az_center_rad());
  const ElevationInterval field = fl.geometry().field_band();
  ASSERT_TRUE(s.uniform);
  ASSERT_FALSE(s.uniform->row_elevation_rad.empty());
  // The rows and the plan are absolute elevations inside the field, reaching below -fov_v/2.
  EXPECT_NEAR(s.uniform->row_elevation_rad.front(), field.top_rad, 0.01);
  EXPECT_NEAR(s.uniform->row_elevation_rad.back(), field.bottom_rad, 0.01);
  EXPECT_LT(s.uniform->row_elevation_rad.back(), -0.5 * fl.geometry().fov_v_rad());
  for (const float el : s.plan_elevation_rad) {
    EXPECT_LE(el, field.top_rad + 1e-6);
    EXPECT_GE(el, field.bottom_rad - 1e-6);
  }
  const auto back = decode_snapshot(encode_snapshot(s));
  ASSERT_TRUE(back);
  EXPECT_DOUBLE_EQ(back->el_center_rad, s.el_center_rad);
}

TEST(SnapshotBuilder, HistoryKeepsTheNewestPoints) {
  const ScanGeometry g;
  SnapshotBuilder builder("x", g, 20.0, 2);
  for (std::uint64_t f = 0; f < 5; ++f) {
    loop::StageTimes t;
    t.receiver_ms = static_cast<double>(f);
    builder.add_times(f, t);
  }
  const Snapshot s = builder.snapshot();
  EXPECT_EQ(s.history.frame, (std::vector<float>{3.0f, 4.0f}));
  EXPECT_EQ(s.history.receiver_ms, (std::vector<float>{3.0f, 4.0f}));
  EXPECT_THROW(SnapshotBuilder("x", g, 20.0, 0), ConfigError);
}

TEST(SnapshotBuilder, CountsAStageOverItsBudgetAsADeadlineMiss) {
  const ScanGeometry g;
  SnapshotBuilder builder("x", g);
  loop::StageTimes t;
  t.attention_ms = 49.0;
  builder.add_times(0, t);
  EXPECT_EQ(builder.deadline_misses(), 0u);
  t.attention_ms = 51.0;
  builder.add_times(2, t);
  t = {};
  t.scan_ms = 100.0;  // the simulator is not part of the paper's loop
  builder.add_times(4, t);
  EXPECT_EQ(builder.deadline_misses(), 1u);
}

/// Sends control messages as a page would and reads the acknowledgements.
class Page {
 public:
  explicit Page(int port) : ws_(ioc_) {
    beast::get_lowest_layer(ws_).expires_after(5s);
    beast::get_lowest_layer(ws_).connect(
        {asio::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)});
    ws_.handshake("127.0.0.1:" + std::to_string(port), "/ws");
  }
  void send(const std::string& text) {
    ws_.text(true);
    ws_.write(asio::buffer(text));
  }
  std::string read_text() {
    for (int i = 0; i < 100; ++i) {
      beast::get_lowest_layer(ws_).expires_after(5s);
      beast::flat_buffer b;
      ws_.read(b);
      if (ws_.got_text()) return beast::buffers_to_string(b.data());
    }
    return {};
  }

 private:
  asio::io_context ioc_;
  websocket::stream<beast::tcp_stream> ws_;
};

/// Polls until the server has `n` requests queued handled by controls.poll, bounded.
void poll_until_acked(LoopControls& controls, ViewerServer& server, loop::FoveationLoop& fl,
                      std::uint64_t controls_expected) {
  for (int i = 0; i < 500 && server.stats().controls < controls_expected; ++i) {
    std::this_thread::sleep_for(10ms);
  }
  controls.poll(server, fl);
}

TEST(LoopControls, PauseStepResumeAndSettingsFromAPage) {
  ViewerConfig config;
  config.port = 0;
  ViewerServer server(config);
  Page page(server.port());
  loop::FoveationLoop fl = make_loop();
  LoopControls controls;
  EXPECT_TRUE(controls.may_step());

  page.send(R"({"id":1,"type":"pause"})");
  poll_until_acked(controls, server, fl, 1);
  EXPECT_EQ(page.read_text(), R"({"ack":1,"frame":0,"message":"paused before frame 0","ok":true})");
  EXPECT_FALSE(controls.may_step());

  page.send(R"({"id":2,"type":"step"})");
  poll_until_acked(controls, server, fl, 2);
  EXPECT_EQ(page.read_text(), R"({"ack":2,"frame":0,"message":"one step: frame 0","ok":true})");
  EXPECT_TRUE(controls.may_step());
  controls.stepped();
  EXPECT_FALSE(controls.may_step());

  page.send(R"({"id":3,"type":"set","threshold":0.5})");
  poll_until_acked(controls, server, fl, 3);
  EXPECT_EQ(page.read_text(),
            R"({"ack":3,"frame":0,"message":"in effect from frame 0","ok":true})");
  EXPECT_DOUBLE_EQ(fl.config().planner.wta.threshold, 0.5);
  EXPECT_TRUE(fl.config().attention.background.heuristics);

  page.send(R"({"id":4,"type":"set","heuristics":false,"threshold":7})");
  poll_until_acked(controls, server, fl, 4);
  const std::string refused = page.read_text();
  EXPECT_NE(refused.find(R"("ok":false)"), std::string::npos) << refused;
  EXPECT_NE(refused.find("planner.wta.threshold"), std::string::npos) << refused;
  EXPECT_TRUE(fl.config().attention.background.heuristics);  // nothing changed

  page.send(R"({"id":5,"type":"set","heuristics":false})");
  poll_until_acked(controls, server, fl, 5);
  EXPECT_EQ(
      page.read_text(),
      R"x({"ack":5,"frame":0,"message":"in effect from frame 0 (attention restarted)","ok":true})x");
  EXPECT_FALSE(fl.config().attention.background.heuristics);
  const ControlState st = controls.state(fl);
  EXPECT_FALSE(st.heuristics);
  EXPECT_DOUBLE_EQ(st.threshold, 0.5);
  EXPECT_TRUE(st.paused);
  EXPECT_EQ(st.attention_choices.front(), "background");

  page.send(R"({"id":6,"type":"resume"})");
  poll_until_acked(controls, server, fl, 6);
  EXPECT_EQ(page.read_text(), R"({"ack":6,"frame":0,"message":"running from frame 0","ok":true})");
  EXPECT_TRUE(controls.may_step());

  page.send(R"({"id":7,"type":"step"})");
  poll_until_acked(controls, server, fl, 7);
  EXPECT_EQ(page.read_text(),
            R"({"ack":7,"frame":0,"message":"step needs pause first","ok":false})");
}

}  // namespace
}  // namespace fovea::viewer
