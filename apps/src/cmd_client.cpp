// `fovea client`: the robot: subscribes, measures, saves, steers (docs/protocol.md).

#include <charconv>
#include <cstdio>
#include <fstream>
#include <memory>

#include "commands.hpp"
#include "options.hpp"
#include "recording.hpp"
#include "stats_output.hpp"
#include "fovea/core/units.hpp"
#include "fovea/runtime/client.hpp"
#include "fovea/runtime/run_control.hpp"

namespace fovea::app {
namespace {

struct ClientOptions {
  std::string node;
  std::string name = "fovea-client";
  std::string save;
  bool ply = false;
  bool overwrite = false;
  std::vector<std::string> streams;
  std::string attention;
  std::vector<std::string> params;
  std::string heuristics;
  std::string roi;
  std::uint32_t roi_frames = 0;
  bool withdraw = false;
  StopOptions stop;
  RecordOptions record;
};

double parse_number(const std::string& text, const std::string& option) {
  double value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || ec != std::errc{} || end != text.data() + text.size()) {
    throw CLI::ValidationError(option, "'" + text + "' is not a number");
  }
  return value;
}

std::vector<protocol::UserInput> inputs_of(const ClientOptions& o) {
  std::vector<protocol::UserInput> inputs;
  if (!o.attention.empty() || !o.params.empty()) {
    protocol::UserInput in;
    in.kind = protocol::UserInputKind::set_attention;
    in.algorithm = o.attention.empty() ? "background" : o.attention;
    for (const std::string& p : o.params) {
      const auto eq = p.find('=');
      if (eq == std::string::npos || eq == 0) {
        throw CLI::ValidationError("--param", "'" + p + "' is not NAME=VALUE");
      }
      in.parameters.push_back({p.substr(0, eq), parse_number(p.substr(eq + 1), "--param")});
    }
    inputs.push_back(in);
  }
  if (!o.heuristics.empty()) {
    if (o.heuristics != "on" && o.heuristics != "off") {
      throw CLI::ValidationError("--heuristics", "must be on or off");
    }
    protocol::UserInput in;
    in.kind = protocol::UserInputKind::set_heuristics;
    in.heuristics = o.heuristics == "on";
    inputs.push_back(in);
  }
  if (!o.roi.empty()) {
    const auto colon = o.roi.find(':');
    if (colon == std::string::npos)
      throw CLI::ValidationError("--roi", "must be TOP_DEG:BOTTOM_DEG");
    protocol::UserInput in;
    in.kind = protocol::UserInputKind::roi_band;
    in.band.top_rad = deg_to_rad(parse_number(o.roi.substr(0, colon), "--roi"));
    in.band.bottom_rad = deg_to_rad(parse_number(o.roi.substr(colon + 1), "--roi"));
    in.frames = o.roi_frames;
    inputs.push_back(in);
  }
  if (o.withdraw) {
    protocol::UserInput in;
    in.kind = protocol::UserInputKind::withdraw;
    inputs.push_back(in);
  }
  return inputs;
}

void run_client(const ClientOptions& o) {
  runtime::ClientConfig config;
  config.node = runtime::parse_endpoint(o.node, "--node", false);
  config.name = o.name;
  if (!o.streams.empty()) {
    config.streams = 0;
    for (const auto& s : o.streams) {
      if (s == "frames")
        config.streams |= protocol::kStreamFrames;
      else if (s == "saliency")
        config.streams |= protocol::kStreamSaliency;
      else if (s == "roi")
        config.streams |= protocol::kStreamRoi;
      else
        throw CLI::ValidationError("--streams", "'" + s + "': use frames, saliency, roi");
    }
  }
  if (!o.save.empty()) config.save_dir = o.save;
  config.save_ply = o.ply;
  config.overwrite = o.overwrite;
  config.inputs = inputs_of(o);
  const std::unique_ptr<Recording> recording = open_recording(o.record);
  if (recording) {
    // Hello and frames arrive on the client's thread: the geometry needs no lock.
    auto geometry = std::make_shared<std::optional<ScanGeometry>>();
    config.on_hello = [geometry](const protocol::NodeHello& hello) {
      try {
        geometry->emplace(hello.scanner);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "fovea client: not recording, node's scanner: %s\n", e.what());
      }
    };
    config.on_frame = [geometry, r = recording.get()](const protocol::RangeFrame& m) {
      if (*geometry) r->observe({&m.frame, &**geometry, nullptr, nullptr, 0});
    };
  }
  runtime::RobotClient client(config);
  client.start();
  std::printf("fovea client: connected to %s\n", runtime::to_string(config.node).c_str());
  std::fflush(stdout);
  std::size_t replies_shown = 0;
  auto show_replies = [&] {
    const auto s = client.stats();
    for (; replies_shown < s.replies.size(); ++replies_shown) {
      const auto& r = s.replies[replies_shown];
      std::printf("input #%u %s: %s\n", r.request_id, r.accepted ? "accepted" : "REFUSED",
                  r.reason.c_str());
    }
  };
  const auto reason = runtime::run_until(
      run_limits(o.stop, recording != nullptr),
      [&] {
        show_replies();
        const auto s = client.stats();
        return (o.stop.frames > 0 && s.frames >= o.stop.frames) || !s.connected;
      },
      [&] {
        if (o.stop.stats) print_stats(client.stats());
        if (recording) recording->record_stats("client", to_json(client.stats()));
      });
  client.stop();
  if (recording) {
    recording->record_stats("client", to_json(client.stats()));
    recording->close();
  }
  show_replies();
  const auto stats = client.stats();
  report_stopped("client",
                 std::string(runtime::to_string(reason)) +
                     (stats.connected ? "" : ", " + stats.last_error),
                 stats, o.stop.stats_json);
}

}  // namespace

void add_client_command(CLI::App& app) {
  auto o = std::make_shared<ClientOptions>();
  auto* cmd = app.add_subcommand("client", "the robot: subscribe to a node, measure, save, steer");
  cmd->add_option("--node", o->node, "HOST:PORT of the node")->required();
  cmd->add_option("--name", o->name, "client name shown by the node")->capture_default_str();
  cmd->add_option("--streams", o->streams, "frames, saliency, roi (default: all)")->delimiter(',');
  cmd->add_option("--save", o->save, "save frames as a range sequence in this folder");
  cmd->add_flag("--ply", o->ply, "also save one PLY point cloud per frame (needs --save)");
  cmd->add_flag("--overwrite", o->overwrite, "replace a sequence already in the --save folder");
  cmd->add_option("--attention", o->attention, "user input: attention algorithm to use");
  cmd->add_option("--param", o->params, "user input: NAME=VALUE attention/planner parameter");
  cmd->add_option("--heuristics", o->heuristics, "user input: on or off");
  cmd->add_option("--roi", o->roi, "user input: sample TOP_DEG:BOTTOM_DEG densely");
  cmd->add_option("--roi-frames", o->roi_frames,
                  "uniform frames the --roi band lasts (0: until withdrawn)");
  cmd->add_flag("--withdraw", o->withdraw, "user input: back to the node's start-up settings");
  add_stop_options(cmd, o->stop, "stop after this many frames (0: no limit)");
  add_record_options(cmd, o->record);
  cmd->callback([o] { run_client(*o); });
}

}  // namespace fovea::app
