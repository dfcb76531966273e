// keep_freed_memory(): the buffers of streamed frames are reused, not faulted in afresh.

#include <gtest/gtest.h>
#include <sys/resource.h>

#include <cstdint>
#include <cstdlib>
#include <memory>
#include <thread>
#include <vector>

#include "fovea/core/frame.hpp"
#include "fovea/protocol/codec.hpp"
#include "fovea/runtime/memory.hpp"

namespace fovea::runtime {
namespace {

long minor_faults() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_minflt;
}

/// The node's network path in miniature: a 450 x 80 range frame (with truth) encoded on one
/// thread into a fresh shared buffer, as the node's client thread does, and the buffer freed
/// on another, as the last client's write completion does. Minor page faults per frame after
/// a warm-up.
double faults_per_streamed_frame(int frames) {
  Frame f;
  f.number = 3;
  f.kind = FrameKind::zoomed;
  f.row_elevation_rad.assign(80, 0.1);
  f.col_azimuth_rad.assign(450, 0.2);
  f.range_m = cv::Mat1f(80, 450, 7.5f);
  f.intensity = cv::Mat1f(80, 450, 0.5f);
  f.valid = cv::Mat1b(80, 450, 255);
  f.truth = cv::Mat1b(80, 450, std::uint8_t{0});
  auto stream = [&](int n) {
    for (int i = 0; i < n; ++i) {
      std::shared_ptr<protocol::SharedRangeFrame> shared;
      std::thread encoder([&] {
        shared = std::make_shared<protocol::SharedRangeFrame>();
        protocol::RangeFrame m;
        m.frame = f;
        EXPECT_TRUE(protocol::encode_range_frame_tail(m, *shared));
      });
      encoder.join();
      shared.reset();  // freed here, on the main thread
    }
  };
  stream(5);
  const long before = minor_faults();
  stream(frames);
  return static_cast<double>(minor_faults() - before) / frames;
}

TEST(KeepFreedMemory, StreamedFrameBuffersAreReusedWithoutPageFaults) {
  const double untuned = faults_per_streamed_frame(40);
  const AllocatorTuning t = keep_freed_memory();
  if (!t.applied) GTEST_SKIP() << "not glibc's allocator (a sanitizer's, say): nothing to tune";
  EXPECT_EQ(t.mmap_threshold_bytes, 32L << 20);
  EXPECT_EQ(t.trim_threshold_bytes, 512L << 20);
  const double tuned = faults_per_streamed_frame(40);
  std::printf("minor page faults per streamed frame: %.1f untuned, %.1f tuned\n", untuned, tuned);
  EXPECT_LT(tuned, 10.0);
}

}  // namespace
}  // namespace fovea::runtime
