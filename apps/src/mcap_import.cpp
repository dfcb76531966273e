#include "mcap_import.hpp"

#include "fovea/core/errors.hpp"
#include "fovea/mcap/reader.hpp"
#include "fovea/ros/messages.hpp"

namespace fovea::app {

McapImportSummary import_mcap(const std::filesystem::path& file,
                              const std::filesystem::path& destination, const std::string& topic,
                              const cloud::ImportOptions& o) {
  if (o.poses) throw ConfigError("--poses", "does not apply to an MCAP source");
  if (o.timestamps) throw ConfigError("--timestamps", "does not apply to an MCAP source (the header stamps are used)");
  const std::string name = file.string();
  mcap::McapReader reader(file);
  McapImportSummary s;
  // The channels of the topic; the summary may be absent, then the scan finds them.
  auto on_topic = [&](const mcap::MessageView& m) {
    if (m.channel->topic != topic) return false;
    const std::string schema = m.schema ? m.schema->name : "";
    if (schema != "sensor_msgs/msg/PointCloud2" && schema != "sensor_msgs/PointCloud2") {
      throw FormatError(name, "topic '" + topic + "' carries '" + (schema.empty() ? "no schema" : schema) +
                                  "', not sensor_msgs/msg/PointCloud2");
    }
    if (m.channel->message_encoding != "cdr") {
      throw FormatError(name, "topic '" + topic + "' is encoded as '" + m.channel->message_encoding +
                                  "', not cdr");
    }
    return true;
  };
  auto sweep_of = [&](const mcap::MessageView& m, std::size_t k) {
    ros::PointCloud c = ros::decode_point_cloud(m.data, name + ": " + topic + " message " + std::to_string(k));
    cloud::Sweep sweep;
    sweep.points = std::move(c.points);
    sweep.intensity = std::move(c.intensity);
    sweep.ring = std::move(c.ring);
    sweep.time_s = c.stamp.seconds();
    return std::pair{std::move(sweep), std::move(c)};
  };

  // Pass 1: decode every message, measure the data, collect the stamps.
  std::vector<double> times;
  cloud::LaserRings lasers;
  reader.read_messages([&](const mcap::MessageView& m) {
    if (!on_topic(m)) return;
    auto [sweep, c] = sweep_of(m, times.size());
    if (times.empty()) {
      s.frame_id = c.frame_id;
      lasers = cloud::LaserRings(sweep);
    }
    s.non_finite += c.non_finite;
    times.push_back(*sweep.time_s);
    s.extent.add(sweep);
  });
  s.sweeps = times.size();
  if (s.sweeps == 0) {
    std::string topics;
    for (const auto& [id, ch] : reader.channels()) topics += (topics.empty() ? "" : ", ") + ch.topic;
    throw FormatError(name, "no messages on topic '" + topic + "' (topics: " +
                                (topics.empty() ? "none" : topics) + ")");
  }
  if (s.extent.points == 0) {
    throw FormatError(name, "no message on '" + topic + "' holds a point with a positive finite range");
  }
  if (o.frame_rate_hz) {
    require_in_half_open("--frame-rate", *o.frame_rate_hz, 0.0, 1e6);
    s.frame_rate_hz = *o.frame_rate_hz;
    s.frame_rate_source = "--frame-rate";
  } else {
    s.frame_rate_hz = cloud::frame_rate_from_times(times, name + " " + topic + " header stamps");
    s.frame_rate_source = "the messages' header stamps";
  }
  s.laser_rows_found = lasers.rows_deg().size();
  s.rings_from_scan_order = lasers.from_scan_order();
  s.projection =
      cloud::derive_projection(s.extent, o.projection, lasers.rows_deg(), lasers.ring_rows());

  // Pass 2: project and write.
  const cloud::Projector projector(s.projection);
  cloud::SequenceOptions so;
  so.name = o.name.empty() ? file.stem().string() : o.name;
  so.description = "imported by fovea from " + std::to_string(s.sweeps) +
                   " PointCloud2 messages on " + topic + " of " + file.filename().string();
  so.frame_rate_hz = s.frame_rate_hz;
  so.camera_motion = o.camera_motion;
  so.overwrite = o.overwrite;
  so.intensity_bits = o.intensity_bits;
  if (so.camera_motion != "static" && so.camera_motion != "moving") {
    throw ConfigError("--camera-motion", "'" + so.camera_motion + "': must be static or moving");
  }
  cloud::SweepSequenceWriter writer(destination, projector, so);
  std::size_t k = 0;
  reader.read_messages([&](const mcap::MessageView& m) {
    if (!on_topic(m)) return;
    auto [sweep, c] = sweep_of(m, k++);
    if (!lasers.apply(sweep)) ++s.sweeps_without_scan_rings;  // nearest row for its points
    s.stats += writer.write(sweep);
  });
  writer.finish();
  return s;
}

}  // namespace fovea::app
