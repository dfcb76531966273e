// libFuzzer target: the PointCloud2 decoder (fovea::ros::decode_point_cloud, ros/include/fovea/
// ros/messages.hpp). Input: the CDR message.
// Properties (a violation aborts): decoding either succeeds or throws FormatError; a decoded
// cloud has finite points, one per cell except the non-finite ones counted, and intensity
// empty or one per point.
#include <cstdint>
#include <cstdio>
#include <cstdlib>

#include "fovea/core/errors.hpp"
#include "fovea/ros/messages.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const fovea::ros::PointCloud c = fovea::ros::decode_point_cloud({data, size}, "fuzz");
    const std::uint64_t cells = std::uint64_t(c.width) * c.height;
    bool ok = c.points.size() + c.non_finite == cells &&
              (c.intensity.empty() || c.intensity.size() == c.points.size());
    for (const auto& p : c.points) ok = ok && p.allFinite();
    if (!ok) {
      std::fprintf(stderr, "fuzz_point_cloud: inconsistent cloud\n");
      std::abort();
    }
  } catch (const fovea::FormatError&) {
  }
  return 0;
}
