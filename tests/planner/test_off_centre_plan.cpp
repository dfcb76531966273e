// Plans for a scanner whose field is off-centre (el_center -4.75 deg, 25 deg tall: -17.25 ..
// 7.75 deg) stay inside that field and reach its ends.

#include <gtest/gtest.h>

#include "fovea/core/mirror_plan.hpp"
#include "fovea/core/saliency.hpp"
#include "fovea/core/scan_geometry.hpp"
#include "fovea/core/units.hpp"
#include "fovea/planner/planner.hpp"

namespace fovea::planner {
namespace {

ScanGeometry downward_geometry() {
  ScannerConfig c;
  c.fov_v_deg = 25.0;
  c.el_center_deg = -4.75;
  return ScanGeometry(c);
}

SaliencyMap map_with_rows(const ScanGeometry& g, int first, int last) {
  SaliencyMap map;
  map.frame = 4;
  const int rows = g.lines_per_frame();
  map.saliency = cv::Mat1f(rows, 90, 0.0f);
  for (int i = 0; i < rows; ++i) map.row_elevation_rad.push_back(g.uniform_elevation_rad(i, rows));
  map.saliency(cv::Range(first, last + 1), cv::Range(30, 60)).setTo(0.9f);
  return map;
}

TEST(OffCentrePlan, WtaAndMultiPlansStayInsideTheShiftedField) {
  const ScanGeometry g = downward_geometry();
  const ElevationInterval field = g.field_band();
  const int n = g.lines_per_frame();
  for (const char* algorithm : {"wta", "multi"}) {
    PlannerConfig config;
    config.algorithm = algorithm;
    auto planner = make_planner(config);
    // The lowest rows (below the centred field's -12.5 deg) and the top rows.
    for (const auto& [first, last] : {std::pair{n - 6, n - 1}, std::pair{0, 5}}) {
      const PlanResult r = planner->plan(map_with_rows(g, first, last), g, 1);
      ASSERT_TRUE(r.salient) << algorithm;
      EXPECT_FALSE(check_plan(r.plan, g).has_value()) << algorithm << ": " << *check_plan(r.plan, g);
      EXPECT_LE(r.plan.elevation_rad.front(), field.top_rad + 1e-12);
      EXPECT_GE(r.plan.elevation_rad.back(), field.bottom_rad - 1e-12);
      if (first > 0) {
        EXPECT_LT(r.plan.elevation_rad.back(), deg_to_rad(-12.5)) << algorithm;
      } else {
        EXPECT_GT(r.plan.elevation_rad.front(), deg_to_rad(6.0)) << algorithm;
      }
    }
  }
}

TEST(OffCentrePlan, SpreadLinesClipsToTheField) {
  const ScanGeometry g = downward_geometry();
  const ElevationInterval field = g.field_band();
  const auto lines = spread_lines({ElevationInterval{deg_to_rad(-15.0), deg_to_rad(-30.0)}}, 10,
                                  deg_to_rad(0.082), field);
  ASSERT_EQ(lines.size(), 10u);
  for (const double el : lines) {
    EXPECT_LE(el, deg_to_rad(-15.0) + 1e-12);
    EXPECT_GE(el, field.bottom_rad);
  }
  EXPECT_LT(lines.back(), deg_to_rad(-17.0));
}

}  // namespace
}  // namespace fovea::planner
