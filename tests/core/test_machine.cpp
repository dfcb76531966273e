#include "fovea/core/machine.hpp"

#include <regex>

#include <gtest/gtest.h>

namespace fovea {
namespace {

TEST(Machine, NamesTheCpuAndTheLoad) {
  // Linux, as the tests run: /proc has both.
  const std::string cpu = cpu_model();
  EXPECT_FALSE(cpu.empty());
  EXPECT_NE(cpu, "unknown");
  EXPECT_NE(cpu.front(), ' ');
  EXPECT_TRUE(std::regex_match(load_average(), std::regex(R"(\d+\.\d+ \d+\.\d+ \d+\.\d+)")))
      << load_average();
}

}  // namespace
}  // namespace fovea
