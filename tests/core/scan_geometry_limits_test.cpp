// Scanner configs whose derived counts do not fit an int are rejected with the field named
// (found by fuzz/protocol.cpp through a sensor_hello: the ratio was converted to int, undefined
// behaviour, before it was checked). Regression input: tests/protocol/regressions/.

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

#include "fovea/core/errors.hpp"
#include "fovea/core/scan_geometry.hpp"

namespace fovea {
namespace {

std::string config_error(const ScannerConfig& c) {
  try {
    c.validate();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(ScanGeometryLimits, SamplesPerFrameBeyondIntAreRejected) {
  ScannerConfig c;
  c.frame_rate_hz = 1e-4;  // 1e6 / 1e-4 = 1e10 samples per frame > 2^31 - 1
  const std::string why = config_error(c);
  EXPECT_NE(why.find("scanner.sample_rate_hz / scanner.frame_rate_hz"), std::string::npos) << why;
  EXPECT_NE(why.find("more than 2147483647"), std::string::npos) << why;
  EXPECT_THROW(ScanGeometry{c}, ConfigError);
}

TEST(ScanGeometryLimits, SamplesPerLineBeyondIntAreRejected) {
  ScannerConfig c;
  c.mirror_frequency_hz = 1e-4;  // 1e6 / (2 * 1e-4) = 5e9 samples per line
  const std::string why = config_error(c);
  EXPECT_NE(why.find("scanner.sample_rate_hz / (2 scanner.mirror_frequency_hz)"), std::string::npos)
      << why;
  EXPECT_NE(why.find("more than 2147483647"), std::string::npos) << why;
}

TEST(ScanGeometryLimits, TheLargestRatioThatFitsIsStillAccepted) {
  ScannerConfig c;
  c.sample_rate_hz = 1e9;
  c.frame_rate_hz = 1.0;           // 1e9 samples per frame: fits an int
  c.mirror_frequency_hz = 1000.0;  // 500,000 samples per line, 2,000 lines
  const ScanGeometry g(c);
  EXPECT_EQ(g.samples_per_frame(), 1000000000);
  EXPECT_EQ(g.samples_per_line(), 500000);
  EXPECT_EQ(g.lines_per_frame(), 2000);
}

// Regression input tests/core/regressions/plan_step_limit_below_spacing.bin (fuzz/plan.cpp):
// max_line_step_deg = 5e-310 > 0 was accepted although the uniform plan steps 0.78125 deg.
TEST(ScanGeometryLimits, StepLimitBelowTheUniformSpacingIsRejected) {
  ScannerConfig c;
  c.max_line_step_deg = 0.78;  // uniform spacing 62.5 / 80 = 0.78125 deg
  const std::string why = config_error(c);
  EXPECT_NE(why.find("scanner.max_line_step_deg"), std::string::npos) << why;
  EXPECT_NE(why.find("below the uniform line spacing 0.781250 deg"), std::string::npos) << why;
  c.max_line_step_deg = 0.78125;  // exactly the spacing: the tightest allowed
  EXPECT_EQ(config_error(c), "");
  c.max_line_step_deg = 0.0;  // unlimited
  EXPECT_EQ(config_error(c), "");
}

TEST(ScanGeometryLimits, FuzzerFoundStepLimitInputIsRejected) {
  const auto path = std::filesystem::path(FOVEA_SOURCE_DIR) /
                    "tests/core/regressions/plan_step_limit_below_spacing.bin";
  std::ifstream in(path, std::ios::binary);
  ASSERT_TRUE(in) << path;
  std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_GE(bytes.size(), 72u);
  ScannerConfig c;
  double* fields[9] = {&c.fov_h_deg,
                       &c.fov_v_deg,
                       &c.sample_rate_hz,
                       &c.frame_rate_hz,
                       &c.mirror_frequency_hz,
                       &c.blanking_share,
                       &c.optical_resolution_deg,
                       &c.max_line_step_deg,
                       &c.flyback_s};
  for (int i = 0; i < 9; ++i) std::memcpy(fields[i], bytes.data() + 8 * i, 8);
  EXPECT_GT(c.max_line_step_deg, 0.0);
  EXPECT_LT(c.max_line_step_deg, 1e-300);
  // The optical resolution of this input is a denormal too: still > 0, so only the step limit
  // (checked last, after the ratios) is wrong.
  const std::string why = config_error(c);
  EXPECT_NE(why.find("scanner.max_line_step_deg"), std::string::npos) << why;
}

// Regression input tests/core/regressions/plan_lines_overflow.bin (fuzz/plan.cpp): denormal
// rates whose ratio fits an int, but 1 / frame_rate_hz overflows to inf lines per frame.
TEST(ScanGeometryLimits, DenormalRatesGivingInfiniteLinesAreRejected) {
  ScannerConfig c;
  c.sample_rate_hz = 7.292902105805164e-304;
  c.frame_rate_hz = 8.06876849123e-313;          // 9.04e8 samples per frame: fits an int
  c.mirror_frequency_hz = 2.0655508549555e-310;  // 1 / frame_rate_hz = inf
  const std::string why = config_error(c);
  EXPECT_NE(why.find("scanner.mirror_frequency_hz"), std::string::npos) << why;
  EXPECT_NE(why.find("inf lines per frame, more than 2147483647"), std::string::npos) << why;
}

}  // namespace
}  // namespace fovea
