// The planners' and zoom refinement's configurations, checked row by row from their tables.

#include <gtest/gtest.h>

#include "../support/param_table_checks.hpp"
#include "fovea/planner/edge_refiner.hpp"
#include "fovea/planner/planner.hpp"

namespace fovea::planner {
namespace {

TEST(PlannerConfigTables, EveryRowIsValidatedAndSettable) {
  test::check_param_table(WtaConfig::params(), "planner.wta.");
  test::check_param_table(MultiConfig::params(), "planner.multi.");
  test::check_param_table(PredictConfig::params(), "planner.predict.");
  test::check_param_table(RefineConfig::params(), "loop.refine.");
}

}  // namespace
}  // namespace fovea::planner
