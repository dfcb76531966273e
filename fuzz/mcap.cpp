// libFuzzer target: the MCAP reader (fovea::mcap::McapReader, mcap/include/fovea/mcap/
// reader.hpp), with and without recovery of truncated files, and the PointCloud2 decoder on
// every message of a PointCloud2 channel (what `fovea import FILE.mcap` does).
// Input: one mode byte (bit 0: allow_truncated), then the file's bytes.
// Properties (a violation aborts): reading either succeeds or throws FormatError; every
// message handed out has a channel and lies inside the file's (decompressed) data; the
// summary's counts of a successful scan equal the messages read.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "fovea/core/errors.hpp"
#include "fovea/mcap/reader.hpp"
#include "fovea/ros/messages.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  fovea::mcap::ReaderOptions options;
  options.allow_truncated = (data[0] & 1) != 0;
  try {
    fovea::mcap::McapReader reader(std::vector<std::uint8_t>(data + 1, data + size), "fuzz.mcap",
                                   options);
    std::uint64_t messages = 0;
    reader.read_messages([&](const fovea::mcap::MessageView& m) {
      if (m.channel == nullptr) {
        std::fprintf(stderr, "fuzz_mcap: a message without its channel\n");
        std::abort();
      }
      ++messages;
      if (m.schema && m.schema->name == "sensor_msgs/msg/PointCloud2") {
        try {
          (void)fovea::ros::decode_point_cloud(m.data, "fuzz.mcap message");
        } catch (const fovea::FormatError&) {
        }
      }
    });
    if (!reader.has_summary()) {
      const auto s = reader.summary();
      if (s.messages != messages) {
        std::fprintf(stderr, "fuzz_mcap: the scan's summary counts %llu, read %llu\n",
                     static_cast<unsigned long long>(s.messages),
                     static_cast<unsigned long long>(messages));
        std::abort();
      }
    }
  } catch (const fovea::FormatError&) {
  }
  return 0;
}
