// The OpenCV peers behind fovea's Attention interface: a synthetic moving blob is found, invalid
// pixels are never salient and do not disturb the model, malformed frames are named, the
// range-tuned variants see what the value scale of OpenCV's defaults cannot.

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "fovea/core/errors.hpp"
#include "fovea/peers/peers.hpp"

namespace fovea::peers {
namespace {

constexpr int kWidth = 64;
constexpr int kHeight = 40;

/// A wall at `wall_m` with 12 mm Gaussian noise, a square blob of `blob` px at `blob_m` whose
/// left edge is at column `blob_col` (none when < 0), rows 15..15+blob.
Frame scene_frame(std::uint64_t number, int blob_col, std::mt19937& rng, double wall_m = 8.0,
                  double blob_m = 4.0, int blob = 8) {
  Frame f;
  f.number = number;
  std::normal_distribution<float> noise(0.0f, 0.012f);
  f.range_m.create(kHeight, kWidth);
  f.valid.create(kHeight, kWidth);
  f.valid.setTo(255);
  f.truth.create(kHeight, kWidth);
  f.truth.setTo(kTruthBackground);
  for (int i = 0; i < kHeight; ++i) {
    for (int j = 0; j < kWidth; ++j) {
      const bool on_blob =
          blob_col >= 0 && j >= blob_col && j < blob_col + blob && i >= 15 && i < 15 + blob;
      f.range_m(i, j) = static_cast<float>(on_blob ? blob_m : wall_m) + noise(rng);
      if (on_blob) f.truth(i, j) = kTruthMoving;
    }
  }
  for (int i = 0; i < kHeight; ++i) f.row_elevation_rad.push_back(0.5 - 0.01 * i);
  for (int j = 0; j < kWidth; ++j) f.col_azimuth_rad.push_back(0.7 - 0.01 * j);
  return f;
}

double mean_where(const cv::Mat1f& saliency, const cv::Mat1b& mask) {
  return cv::mean(saliency, mask)[0];
}

class EveryPeer : public ::testing::TestWithParam<std::string> {};

TEST_P(EveryPeer, FindsAMovingBlobAndLeavesTheWallAlone) {
  PeerConfig config;
  config.algorithm = GetParam();
  auto peer = make_peer(config);
  EXPECT_EQ(peer->name(), GetParam());
  std::mt19937 rng(7);
  // 75 frames of the empty wall, then the blob jumps its own width (8 px) per frame from
  // column 4 (every blob pixel is new on every frame).
  SaliencyMap map;
  for (std::uint64_t n = 0; n < 75; ++n) peer->process_into(scene_frame(n, -1, rng), map);
  EXPECT_LT(cv::mean(map.saliency)[0], 0.01) << "empty wall after 75 frames";
  Frame f;
  for (int k = 0; k < 5; ++k) {
    f = scene_frame(75 + k, 4 + 8 * k, rng);
    peer->process_into(f, map);
  }
  ASSERT_EQ(map.saliency.size(), f.range_m.size());
  EXPECT_EQ(map.frame, 79u);
  EXPECT_EQ(map.row_elevation_rad, f.row_elevation_rad);
  const double object = mean_where(map.saliency, f.truth == kTruthMoving);
  const double background = mean_where(map.saliency, f.truth == kTruthBackground);
  EXPECT_GT(object, 0.5) << GetParam();
  EXPECT_LT(background, 0.02) << GetParam();
  double lo = 0, hi = 0;
  cv::minMaxLoc(map.saliency, &lo, &hi);
  EXPECT_EQ(lo, 0.0);
  EXPECT_EQ(hi, 1.0);  // a mask: 0 or 1
  EXPECT_EQ(peer->stats().frames, 80u);
  EXPECT_EQ(peer->stats().malformed_frames, 0u);
}

TEST_P(EveryPeer, InvalidPixelsAreNeverSalientAndDoNotLookLikeMotion) {
  PeerConfig config;
  config.algorithm = GetParam();
  auto peer = make_peer(config);
  std::mt19937 rng(11);
  std::bernoulli_distribution dropout(0.05);
  SaliencyMap map;
  Frame f;
  for (int n = 0; n < 80; ++n) {
    // The blob jumps 8 px per frame and ends at columns 20..27 (frames 77..79 at columns 4,
    // 12, 20), but columns 20..23 never return.
    f = scene_frame(static_cast<std::uint64_t>(n), n >= 77 ? 20 + 8 * (n - 79) : -1, rng);
    f.range_m.colRange(20, 24).setTo(0.0f);
    f.valid.colRange(20, 24).setTo(0);
    // 5% random dropouts elsewhere (range 0, valid 0), and a missing cell block.
    for (int i = 0; i < kHeight; ++i) {
      for (int j = 30; j < kWidth; ++j) {
        if (dropout(rng)) {
          f.range_m(i, j) = 0.0f;
          f.valid(i, j) = 0;
        }
      }
    }
    f.missing.create(kHeight, kWidth);
    f.missing.setTo(0);
    f.missing(cv::Rect(40, 0, 8, 6)).setTo(255);  // valid says 255 but no sample arrived
    f.range_m(cv::Rect(40, 0, 8, 6)).setTo(1.0f);
    peer->process_into(f, map);
  }
  EXPECT_EQ(cv::countNonZero(map.saliency.colRange(20, 24)), 0);
  EXPECT_EQ(cv::countNonZero(map.saliency(cv::Rect(40, 0, 8, 6))), 0);
  cv::Mat1b dropped = f.valid == 0;
  EXPECT_EQ(mean_where(map.saliency, dropped), 0.0);
  // The wall with dropouts is not salient (held ranges, no 0-metre flicker).
  EXPECT_LT(cv::mean(map.saliency.colRange(30, kWidth))[0], 0.02) << GetParam();
  // The valid half of the blob is.
  EXPECT_GT(cv::mean(map.saliency(cv::Rect(24, 15, 4, 8)))[0], 0.5) << GetParam();
}

TEST_P(EveryPeer, MalformedFramesAreNamedAndAnsweredWithZeros) {
  PeerConfig config;
  config.algorithm = GetParam();
  auto peer = make_peer(config);
  std::mt19937 rng(3);
  Frame f = scene_frame(0, 10, rng);
  f.valid = cv::Mat1b(kHeight, kWidth - 1, std::uint8_t{255});
  SaliencyMap map = peer->process(f);
  EXPECT_EQ(map.saliency.size(), f.range_m.size());
  EXPECT_EQ(cv::countNonZero(map.saliency), 0);
  EXPECT_EQ(peer->stats().malformed_frames, 1u);
  EXPECT_EQ(peer->stats().frames, 0u);
  EXPECT_EQ(peer->stats().last_error, "valid is 63 x 40, range_m 64 x 40");

  f = scene_frame(1, 10, rng);
  f.row_elevation_rad.pop_back();
  map = peer->process(f);
  EXPECT_EQ(peer->stats().last_error, "row_elevation_rad has 39 entries for 40 rows");
  f = scene_frame(2, 10, rng);
  f.missing = cv::Mat1b(3, 3, std::uint8_t{0});
  map = peer->process(f);
  EXPECT_EQ(peer->stats().last_error, "missing is 3 x 3, range_m 64 x 40");
  f = Frame{};
  map = peer->process(f);
  EXPECT_TRUE(map.saliency.empty());
  EXPECT_EQ(peer->stats().last_error, "range_m is empty");
  EXPECT_EQ(peer->stats().malformed_frames, 4u);
  EXPECT_EQ(peer->stats().frames, 0u);
}

TEST_P(EveryPeer, ASizeChangeRestartsTheSubtractor) {
  PeerConfig config;
  config.algorithm = GetParam();
  auto peer = make_peer(config);
  std::mt19937 rng(5);
  Frame f = scene_frame(0, -1, rng);
  SaliencyMap map = peer->process(f);
  EXPECT_EQ(peer->stats().restarts, 0u);
  Frame small;
  small.range_m = f.range_m(cv::Rect(0, 0, 32, 20)).clone();
  small.valid = f.valid(cv::Rect(0, 0, 32, 20)).clone();
  small.row_elevation_rad.assign(f.row_elevation_rad.begin(), f.row_elevation_rad.begin() + 20);
  map = peer->process(small);  // OpenCV would throw on a size change without the restart
  EXPECT_EQ(map.saliency.size(), cv::Size(32, 20));
  EXPECT_EQ(peer->stats().restarts, 1u);
  EXPECT_EQ(peer->stats().malformed_frames, 0u);
  peer->reset();
  EXPECT_EQ(peer->stats().restarts, 2u);
  map = peer->process(small);
  EXPECT_EQ(peer->stats().frames, 3u);
}

std::vector<std::string> built_in_names() {
  std::vector<std::string> names;
  for (const auto& a : peer_algorithms()) names.push_back(a.name);
  return names;
}

INSTANTIATE_TEST_SUITE_P(Peers, EveryPeer, ::testing::ValuesIn(built_in_names()),
                         [](const auto& info) {
                           std::string n = info.param;
                           for (char& c : n) c = c == '-' ? '_' : c;
                           return n;
                         });

TEST(Peers, MogTwoAndKnnAreAlwaysBuilt) {
  const auto names = built_in_names();
  for (const char* n : {"mog2", "mog2-range", "knn", "knn-range"}) {
    EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
  }
  for (const auto& a : peer_algorithms()) EXPECT_FALSE(a.description.empty()) << a.name;
}

// The value scale: 255 units = 20 m, so a unit is 7.84 cm. MOG2's defaults (varMin 4 units^2,
// i.e. sigma >= 2 units = 15.7 cm, threshold sqrt(16) = 4 sigma = 63 cm) cannot see a box
// 30 cm in front of the wall; the range-tuned MOG2 (sigma >= 2 cm, 3 sigma = 6 cm) does.
TEST(Peers, RangeTunedMogTwoSeesAStepTheDefaultsCannot) {
  PeerConfig defaults;
  PeerConfig tuned;
  tuned.algorithm = "mog2-range";
  auto a = make_peer(defaults);
  auto b = make_peer(tuned);
  std::mt19937 rng(9);
  SaliencyMap ma, mb;
  Frame f;
  for (int n = 0; n < 80; ++n) {
    f = scene_frame(static_cast<std::uint64_t>(n), n >= 70 ? 10 + 3 * (n - 70) : -1, rng, 8.0, 7.7,
                    10);
    a->process_into(f, ma);
    b->process_into(f, mb);
  }
  const cv::Mat1b object = f.truth == kTruthMoving;
  EXPECT_LT(mean_where(ma.saliency, object), 0.05);
  EXPECT_GT(mean_where(mb.saliency, object), 0.7);
  EXPECT_LT(mean_where(mb.saliency, f.truth == kTruthBackground), 0.01);
}

TEST(Peers, BadConfigurationNamesTheField) {
  PeerConfig c;
  c.algorithm = "vibe";
  try {
    make_peer(c);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "peers.algorithm");
    EXPECT_NE(std::string(e.what()).find("mog2"), std::string::npos) << e.what();
  }
  auto field_of = [](PeerConfig bad) -> std::string {
    try {
      bad.validate();
    } catch (const ConfigError& e) {
      return e.field();
    }
    return "";
  };
  PeerConfig bad;
  bad.max_range_m = 0.0;
  EXPECT_EQ(field_of(bad), "peers.max_range_m");
  bad = {};
  bad.history_frames = 0.5;
  EXPECT_EQ(field_of(bad), "peers.history_frames");
  bad = {};
  bad.match_sigmas = NAN;
  EXPECT_EQ(field_of(bad), "peers.match_sigmas");
  bad = {};
  bad.min_sigma_m = -0.01;
  EXPECT_EQ(field_of(bad), "peers.min_sigma_m");
  bad = {};
  bad.initial_sigma_m = 11.0;
  EXPECT_EQ(field_of(bad), "peers.initial_sigma_m");
  EXPECT_EQ(field_of(PeerConfig{}), "");
}

}  // namespace
}  // namespace fovea::peers
