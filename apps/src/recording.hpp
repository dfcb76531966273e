#pragma once
// `--record FILE.mcap [--record-compression zstd|lz4|none]` of `fovea run`, `fovea node` and
// `fovea client`, and `fovea info FILE.mcap` (docs/mcap.md).

#include <filesystem>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "fovea/ros/channel.hpp"

namespace fovea::app {

struct RecordOptions {
  std::string path;  ///< empty: no recording
  std::string compression = "zstd";
};
void add_record_options(CLI::App* cmd, RecordOptions& options);

/// An MCAP recording fed with the loop's frame events (off the caller's thread, bounded,
/// dropping and counting). observe() is thread-safe and never waits on the disk.
class Recording {
 public:
  explicit Recording(const RecordOptions& options);  // throws ConfigError / FormatError
  ~Recording();
  void observe(const ros::FrameEvent& event);
  /// Records a program's statistics (a JSON object's text) on /fovea/stats as {name: stats}.
  void record_stats(const std::string& name, const std::string& json_text);
  /// Publishes what is queued, ends the file and prints one line about it. Idempotent.
  void close();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// A recording when options.path is set, else null.
std::unique_ptr<Recording> open_recording(const RecordOptions& options);

/// True for a path ending in ".mcap" (what `fovea info` and `fovea import` treat as MCAP).
bool is_mcap_path(const std::filesystem::path& path);
/// `fovea info FILE.mcap`: profile, channels with schema and message counts, time span.
/// recover: a file without its footer is read up to its last complete record.
void print_mcap_info(const std::filesystem::path& path, bool recover = false);

}  // namespace fovea::app
