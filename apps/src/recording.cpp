#include "recording.hpp"

#include <algorithm>
#include <cstdio>

#include <nlohmann/json.hpp>

#include "fovea/mcap/reader.hpp"
#include "fovea/mcap/writer.hpp"
#include "fovea/ros/async_publisher.hpp"

namespace fovea::app {

void add_record_options(CLI::App* cmd, RecordOptions& o) {
  cmd->add_option("--record", o.path,
                  "record the frames, images, plans and stats as MCAP (ros2 profile) into FILE");
  cmd->add_option("--record-compression", o.compression, "chunk compression: zstd, lz4 or none")
      ->capture_default_str()
      ->check(CLI::IsMember({"zstd", "lz4", "none"}));
}

struct Recording::Impl {
  static constexpr std::size_t kQueueFrames = 64;  // frame events waiting for the encoder
  std::string path;
  mcap::McapWriter writer;
  ros::AsyncFramePublisher publisher;
  bool closed = false;
  static mcap::WriterConfig config(const RecordOptions& o) {
    mcap::WriterConfig c;
    c.compression = mcap::parse_compression(o.compression, "--record-compression");
    return c;
  }
  explicit Impl(const RecordOptions& o)
      : path(o.path), writer(o.path, config(o)), publisher(writer, ros::PublisherConfig{}, kQueueFrames) {}
};

Recording::Recording(const RecordOptions& options) : impl_(std::make_unique<Impl>(options)) {}

Recording::~Recording() {
  try {
    close();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "record: %s\n", e.what());
  }
}

void Recording::observe(const ros::FrameEvent& event) {
  impl_->publisher.publish(event, ros::wall_time_ns());
}

void Recording::record_stats(const std::string& name, const std::string& json_text) {
  if (impl_->closed) return;
  impl_->publisher.publish_stats({{name, nlohmann::json::parse(json_text)}}, ros::wall_time_ns());
}

void Recording::close() {
  if (impl_->closed) return;
  impl_->closed = true;
  impl_->publisher.stop();
  impl_->writer.close();
  const auto p = impl_->publisher.stats();
  const auto w = impl_->writer.stats();
  std::printf(
      "record: %s: %llu frames, %llu messages in %llu chunks, %.2f MB (%.2f MB uncompressed); "
      "dropped %llu frames, %llu messages\n",
      impl_->path.c_str(), static_cast<unsigned long long>(p.events),
      static_cast<unsigned long long>(w.written), static_cast<unsigned long long>(w.chunks),
      w.bytes / 1e6, w.uncompressed / 1e6, static_cast<unsigned long long>(p.dropped),
      static_cast<unsigned long long>(w.dropped));
  std::fflush(stdout);
}

std::unique_ptr<Recording> open_recording(const RecordOptions& options) {
  if (options.path.empty()) return nullptr;
  return std::make_unique<Recording>(options);
}

bool is_mcap_path(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".mcap";
}

void print_mcap_info(const std::filesystem::path& path, bool recover) {
  mcap::McapReader reader(path, mcap::ReaderOptions{recover});
  // Reading every message checks every CRC, so a file that passes here is valid as a whole.
  mcap::RecordingSummary scanned;
  std::map<std::uint16_t, std::uint64_t> counts;
  reader.read_messages([&](const mcap::MessageView& m) {
    if (scanned.messages == 0 || m.log_time < scanned.start_time) scanned.start_time = m.log_time;
    if (scanned.messages == 0 || m.log_time > scanned.end_time) scanned.end_time = m.log_time;
    ++scanned.messages;
    ++counts[m.channel->id];
  });
  const mcap::RecordingSummary s = reader.summary();
  std::string compressions;
  for (const auto& c : s.compressions) compressions += (compressions.empty() ? "" : ", ") + (c.empty() ? std::string("none") : c);
  std::printf("%s: %s, profile '%s', library '%s'%s\n", path.c_str(),
              reader.truncated() ? "NOT CLOSED, complete records recovered" : "valid MCAP",
              reader.profile().c_str(), reader.library().c_str(),
              reader.has_summary() ? ", indexed (summary)" : ", no summary (read linearly)");
  std::printf("  messages      %llu in %u chunks (%s)\n",
              static_cast<unsigned long long>(scanned.messages), s.chunks,
              compressions.empty() ? "-" : compressions.c_str());
  const double span = scanned.messages ? (scanned.end_time - scanned.start_time) / 1e9 : 0.0;
  std::printf("  time span     %.3f s (log time %.9f .. %.9f)\n", span, scanned.start_time / 1e9,
              scanned.end_time / 1e9);
  if (s.from_statistics && s.messages != scanned.messages) {
    std::printf("  WARNING: the summary's statistics count %llu messages\n",
                static_cast<unsigned long long>(s.messages));
  }
  std::printf("  channels      %zu\n", reader.channels().size());
  for (const auto& [id, ch] : reader.channels()) {
    const auto schema = reader.schemas().find(ch.schema_id);
    const std::string sname = schema == reader.schemas().end() ? "-" : schema->second.name;
    const auto n = counts.count(id) ? counts.at(id) : 0;
    std::printf("    %-28s %8llu msgs  %-5s %s\n", ch.topic.c_str(),
                static_cast<unsigned long long>(n), ch.message_encoding.c_str(), sname.c_str());
  }
}

}  // namespace fovea::app
