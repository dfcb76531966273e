// The spherical projection: known points land in known pixels, the nearest return wins, dropped
// points are counted, defaults are derived from the data, bad configs name their field.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "fovea/cloud/projection.hpp"
#include "fovea/core/errors.hpp"
#include "sweep_writers.hpp"

namespace fovea::test {
namespace {

cloud::Sweep sweep_of(const std::vector<TestPoint>& pts, bool intensity = true) {
  cloud::Sweep s;
  for (const TestPoint& p : pts) {
    s.points.emplace_back(p.x, p.y, p.z);
    if (intensity) s.intensity.push_back(p.intensity);
  }
  return s;
}

// 90 x 30 deg, one degree per pixel, centred on 0 / 0.
cloud::ProjectionConfig degree_grid() {
  cloud::ProjectionConfig c;
  c.fov_h_deg = 90;
  c.fov_v_deg = 30;
  c.width = 90;
  c.height = 30;
  c.range_unit_m = 0.001;
  c.max_range_m = 50;
  return c;
}

TEST(Projection, KnownPointsLandInKnownPixels) {
  const cloud::Projector p(degree_grid());
  int row = -1, col = -1;
  // Column j spans azimuth 45 - j .. 44 - j, row i elevation 15 - i .. 14 - i.
  const TestPoint centre = at(0.5, 0.5, 10);
  ASSERT_TRUE(p.pixel_of({centre.x, centre.y, centre.z}, row, col));
  EXPECT_EQ(row, 14);
  EXPECT_EQ(col, 44);
  const TestPoint left_top = at(44.5, 14.5, 5);
  ASSERT_TRUE(p.pixel_of({left_top.x, left_top.y, left_top.z}, row, col));
  EXPECT_EQ(row, 0);
  EXPECT_EQ(col, 0);
  const TestPoint right_bottom = at(-44.5, -14.5, 5);
  ASSERT_TRUE(p.pixel_of({right_bottom.x, right_bottom.y, right_bottom.z}, row, col));
  EXPECT_EQ(row, 29);
  EXPECT_EQ(col, 89);
  const TestPoint behind = at(180, 0, 5);
  EXPECT_FALSE(p.pixel_of({behind.x, behind.y, behind.z}, row, col));
  const TestPoint above = at(0, 15.5, 5);
  EXPECT_FALSE(p.pixel_of({above.x, above.y, above.z}, row, col));
}

TEST(Projection, NearestReturnWinsAndDroppedPointsAreCounted) {
  const cloud::Projector p(degree_grid());
  std::vector<TestPoint> pts = {at(10.5, 2.5, 12.0, 0.2f), at(10.5, 2.5, 7.0, 0.8f),
                                at(10.5, 2.5, 9.0, 0.4f), at(-20.5, -5.5, 3.25, 0.1f),
                                at(120, 0, 5), at(0, 0, 60)};
  pts.push_back({0, 0, 0, 0});  // a dummy at range 0
  pts.push_back({std::numeric_limits<float>::quiet_NaN(), 0, 0, 0});
  const cloud::ProjectedSweep out = p.project(sweep_of(pts));
  EXPECT_EQ(out.stats.points, 8u);
  EXPECT_EQ(out.stats.projected, 2u);
  EXPECT_EQ(out.stats.occluded, 2u);
  EXPECT_EQ(out.stats.outside, 1u);
  EXPECT_EQ(out.stats.beyond_max, 1u);
  EXPECT_EQ(out.stats.zero_range, 1u);
  EXPECT_EQ(out.stats.non_finite, 1u);
  // Column of azimuth 10.5 is 34, row of elevation 2.5 is 12.
  EXPECT_NEAR(out.frame.range_m(12, 34), 7.0, 1e-5);
  EXPECT_NEAR(out.frame.intensity(12, 34), 0.8, 1e-6);
  EXPECT_NEAR(out.frame.range_m(20, 65), 3.25, 1e-5);
  EXPECT_EQ(cv::countNonZero(out.frame.range_m), 2);
  EXPECT_TRUE(out.frame.row_elevation_rad.empty());
}

TEST(Projection, FullTurnWindowWrapsAroundTheBack) {
  cloud::ProjectionConfig c = degree_grid();
  c.fov_h_deg = 360;
  c.width = 360;
  c.az_center_deg = 180;  // column 0 starts at azimuth 360 = 0, the seam is forward
  const cloud::Projector p(c);
  int row = 0, col = 0;
  const TestPoint back = at(-179.5, 0.5, 5);  // azimuth 180.5
  ASSERT_TRUE(p.pixel_of({back.x, back.y, back.z}, row, col));
  EXPECT_EQ(col, 179);
  const TestPoint fwd_left = at(0.5, 0.5, 5);
  ASSERT_TRUE(p.pixel_of({fwd_left.x, fwd_left.y, fwd_left.z}, row, col));
  EXPECT_EQ(col, 359);
  const TestPoint fwd_right = at(-0.5, 0.5, 5);
  ASSERT_TRUE(p.pixel_of({fwd_right.x, fwd_right.y, fwd_right.z}, row, col));
  EXPECT_EQ(col, 0);
}

TEST(Projection, UnevenRowsTakeTheNearestLaser) {
  cloud::ProjectionConfig c = degree_grid();
  c.height = 3;
  c.fov_v_deg = 10;
  c.el_center_deg = -1;  // field +4 .. -6
  c.row_elevation_deg = {2.0, 0.0, -3.0};
  const cloud::Projector p(c);
  int row = 0, col = 0;
  auto row_of = [&](double el) {
    const TestPoint q = at(0.5, el, 5);
    return p.pixel_of({q.x, q.y, q.z}, row, col) ? row : -1;
  };
  EXPECT_EQ(row_of(2.9), 0);   // the top row reaches 1 deg (half its spacing) above 2
  EXPECT_EQ(row_of(3.1), -1);
  EXPECT_EQ(row_of(1.1), 0);
  EXPECT_EQ(row_of(0.9), 1);
  EXPECT_EQ(row_of(-1.4), 1);
  EXPECT_EQ(row_of(-1.6), 2);
  EXPECT_EQ(row_of(-4.4), 2);
  EXPECT_EQ(row_of(-4.6), -1);
  const cloud::ProjectedSweep out = p.project(sweep_of({at(0.5, -2.8, 5)}, false));
  ASSERT_EQ(out.frame.row_elevation_rad.size(), 3u);
  EXPECT_NEAR(out.frame.row_elevation_rad[2], -3.0 * M_PI / 180, 1e-12);
  EXPECT_NEAR(out.frame.range_m(2, 44), 5.0, 1e-5);
  EXPECT_TRUE(out.frame.intensity.empty());
}

TEST(Projection, IntensityIsScaledAndClamped) {
  cloud::ProjectionConfig c = degree_grid();
  c.intensity_full_scale = 255;
  const cloud::Projector p(c);
  const auto out = p.project(sweep_of({at(0.5, 0.5, 5, 51.0f), at(5.5, 0.5, 5, 300.0f)}));
  EXPECT_NEAR(out.frame.intensity(14, 44), 0.2, 1e-6);
  EXPECT_NEAR(out.frame.intensity(14, 39), 1.0, 1e-6);
}

TEST(Projection, BadConfigsNameTheirField) {
  auto expect_field = [](cloud::ProjectionConfig c, const std::string& field) {
    try {
      c.validate();
      ADD_FAILURE() << "no ConfigError for " << field;
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.field(), field) << e.what();
    }
  };
  cloud::ProjectionConfig c = degree_grid();
  c.fov_h_deg = 400;
  expect_field(c, "projection.fov_h_deg");
  c = degree_grid();
  c.width = 0;
  expect_field(c, "projection.width");
  c.width = 100000;
  c.height = 1000;
  expect_field(c, "projection.width");  // too many pixels
  c = degree_grid();
  c.el_center_deg = 80;  // 80 + 15 > 90
  expect_field(c, "projection.el_center_deg");
  c = degree_grid();
  c.max_range_m = 70;  // > 65535 mm
  expect_field(c, "projection.max_range_m");
  c = degree_grid();
  c.row_elevation_deg = {1.0, 2.0};
  expect_field(c, "projection.row_elevation_deg");
  c.height = 2;
  expect_field(c, "projection.row_elevation_deg");  // increasing
  c.row_elevation_deg = {20.0, 2.0};
  expect_field(c, "projection.row_elevation_deg");  // outside the field
  c = degree_grid();
  c.ring_row = {0, 1};
  expect_field(c, "projection.ring_row");  // without rows per laser
  c = degree_grid();
  c.intensity_full_scale = 0;
  expect_field(c, "projection.intensity_full_scale");
  EXPECT_THROW(cloud::Projector{c}, ConfigError);
}

TEST(Projection, LaserRingsAreFoundAtTheirElevations) {
  // Unevenly spaced lasers, as a spinning lidar's: finer near the horizon.
  const std::vector<double> lasers = {2.0, 1.6, 1.2, 0.8, 0.4, 0.0, -0.5, -1.0, -1.5,
                                      -2.0, -3.0, -4.0, -5.0, -6.5, -8.0, -10.0};
  const cloud::Sweep s = sweep_of(ring_sweep(lasers, 0.5, 20.0));
  const std::vector<double> found = cloud::find_laser_rows(s);
  ASSERT_EQ(found.size(), lasers.size());
  for (std::size_t i = 0; i < lasers.size(); ++i) EXPECT_NEAR(found[i], lasers[i], 0.02) << i;
  // Points spread evenly in elevation show no rings.
  std::vector<TestPoint> spread;
  for (int k = 0; k < 4000; ++k) spread.push_back(at(k * 0.09, -10.0 + k * 0.003, 10.0));
  EXPECT_TRUE(cloud::find_laser_rows(sweep_of(spread)).empty());
}

// Lasers mounted off the origin, as on an HDL-64E: a laser's points look higher the nearer they
// are (by up to several spacings), so the elevation histogram shows no rings; the points come
// laser by laser, one turn each, starting at 10 deg (KITTI's sweeps start at the camera).
std::vector<TestPoint> off_origin_sweep(const std::vector<double>& lasers) {
  std::vector<TestPoint> pts;
  for (double e : lasers)
    for (int k = 0; k < 720; ++k) {
      const double r = 3.0 + (k * 7) % 28;
      pts.push_back(at(std::remainder(10.25 + 0.5 * k, 360.0), e + 0.1 / r * 180.0 / M_PI, r));
    }
  return pts;
}

TEST(Projection, ScanOrderRingsAreTheTurnsOfTheAzimuth) {
  const std::vector<double> lasers = {2.0, 1.7, 1.4, 1.1, 0.8, 0.5, 0.2, -0.1, -0.5, -1.0};
  cloud::Sweep s = sweep_of(off_origin_sweep(lasers));
  const std::vector<double> histogram_rows = cloud::find_laser_rows(s);
  EXPECT_NE(histogram_rows.size(), lasers.size());  // the histogram cannot tell them apart
  const cloud::ScanOrderRings rings = cloud::find_scan_order_rings(s);
  ASSERT_EQ(rings.first_point.size(), lasers.size());
  for (std::size_t k = 0; k < lasers.size(); ++k) EXPECT_EQ(rings.first_point[k], 720 * k) << k;
  ASSERT_TRUE(cloud::assign_scan_order_rings(s, rings.elevation_deg));
  ASSERT_EQ(s.ring.size(), s.points.size());
  for (std::size_t i = 0; i < s.points.size(); ++i) ASSERT_EQ(s.ring[i], i / 720) << i;
  const std::vector<double> rows = cloud::find_laser_rows(s);  // now from the ring field
  ASSERT_EQ(rows.size(), lasers.size());
  // Each row is its laser's median elevation: the laser's own, plus the median near-return lift.
  for (std::size_t k = 0; k < lasers.size(); ++k)
    EXPECT_NEAR(rows[k] - rows[0], lasers[k] - lasers[0], 1e-3) << k;
  // A ring field already there is the sweep's own: nothing is found or assigned.
  EXPECT_TRUE(cloud::find_scan_order_rings(s).empty());
  EXPECT_FALSE(cloud::assign_scan_order_rings(s, rings.elevation_deg));
}

TEST(Projection, ALaterSweepKeepsTheFirstSweepsRingsByElevation) {
  const std::vector<double> lasers = {2.0, 1.0, 0.0, -1.0, -2.0, -3.5, -5.0, -7.0};
  const cloud::Sweep first = sweep_of(ring_sweep(lasers, 0.5, 20.0));
  const cloud::ScanOrderRings rings = cloud::find_scan_order_rings(first);
  ASSERT_EQ(rings.elevation_deg.size(), lasers.size());
  for (std::size_t i = 0; i < lasers.size(); ++i)
    EXPECT_NEAR(rings.elevation_deg[i], lasers[i], 1e-3) << i;
  // The next sweep lacks the top laser (no returns from it): its runs are one fewer, and each
  // keeps the first sweep's index for its elevation.
  cloud::Sweep later = sweep_of(ring_sweep({1.0, 0.0, -1.0, -2.0, -3.5, -5.0, -7.0}, 0.5, 20.0));
  ASSERT_TRUE(cloud::assign_scan_order_rings(later, rings.elevation_deg));
  EXPECT_EQ(later.ring.front(), 1);
  EXPECT_EQ(later.ring.back(), 7);
}

TEST(Projection, NoScanOrderRingsInCloudsOfAnotherOrder) {
  const std::vector<double> lasers = {2.0, 1.0, 0.0, -1.0, -2.0, -3.5, -5.0, -7.0};
  // Column by column (every laser at one azimuth, then the next): no wraps to speak of.
  std::vector<TestPoint> by_column;
  for (int k = 0; k < 720; ++k)
    for (double e : lasers) by_column.push_back(at(-180.0 + (k + 0.5) * 0.5, e, 20.0));
  EXPECT_TRUE(cloud::find_scan_order_rings(sweep_of(by_column)).empty());
  // Turns in no elevation order (a cloud merged from several sweeps or sensors).
  EXPECT_TRUE(cloud::find_scan_order_rings(
                  sweep_of(ring_sweep({2.0, -3.5, 1.0, -7.0, 0.0, -1.0}, 0.5, 20.0)))
                  .empty());
  // Short runs: points that jump back and forth across the rear.
  std::vector<TestPoint> jitter;
  for (int k = 0; k < 400; ++k) jitter.push_back(at(k % 2 == 0 ? 179.9 : -179.9, -k * 0.01, 10.0));
  EXPECT_TRUE(cloud::find_scan_order_rings(sweep_of(jitter)).empty());
}

TEST(Projection, DefaultsAreDerivedFromTheData) {
  const std::vector<double> lasers = {2.0, 1.0, 0.0, -1.0, -2.0, -4.0, -6.0, -8.0};
  std::vector<TestPoint> pts = ring_sweep(lasers, 0.25, 30.0);
  pts.push_back(at(3.0, -3.0, 79.0));  // the farthest return
  const cloud::Sweep s = sweep_of(pts);
  cloud::DataExtent e;
  e.add(s);
  EXPECT_GT(e.azimuth_coverage(), 0.99);
  EXPECT_NEAR(e.range_max_m, 79.0, 1e-4);
  EXPECT_NEAR(e.el_max_deg, 2.0, 0.021);  // histogram bin edges
  EXPECT_NEAR(e.el_min_deg, -8.0, 0.021);
  const auto rows = cloud::find_laser_rows(s);
  ASSERT_EQ(rows.size(), lasers.size());

  cloud::ProjectionRequest even;
  const cloud::ProjectionConfig c = cloud::derive_projection(e, even, rows);
  EXPECT_EQ(c.fov_h_deg, 90.0);  // a full turn: the forward quarter
  EXPECT_EQ(c.az_center_deg, 0.0);
  EXPECT_NEAR(c.el_center_deg, -3.0, 0.021);
  EXPECT_DOUBLE_EQ(c.range_unit_m, 0.002);  // 79 m does not fit 65535 mm
  EXPECT_EQ(c.max_range_m, std::ceil(e.range_max_m));  // 79 m in float, rounded up
  EXPECT_GE(c.max_range_m, 79.0);
  EXPECT_EQ(c.intensity_full_scale, 1.0);
  // Mean laser spacing 10/7 deg; azimuth spacing 0.25 deg.
  EXPECT_NEAR(c.fov_v_deg, 10.0 + 10.0 / 7.0, 0.041);
  EXPECT_EQ(c.height, 8);
  EXPECT_NEAR(c.width, 360, 2);
  EXPECT_TRUE(c.row_elevation_deg.empty());

  cloud::ProjectionRequest per_laser;
  per_laser.rows = "lasers";
  const cloud::ProjectionConfig l = cloud::derive_projection(e, per_laser, rows);
  ASSERT_EQ(l.row_elevation_deg.size(), lasers.size());
  EXPECT_EQ(l.height, 8);
  EXPECT_NEAR(l.el_center_deg + l.fov_v_deg / 2, 2.5, 0.03);
  EXPECT_NEAR(l.el_center_deg - l.fov_v_deg / 2, -9.0, 0.03);

  cloud::ProjectionRequest given;
  given.fov_h_deg = 120;
  given.az_center_deg = 30;
  given.resolution_h_deg = 0.5;
  given.height = 20;
  given.range_unit_m = 0.005;
  const cloud::ProjectionConfig g = cloud::derive_projection(e, given, rows);
  EXPECT_EQ(g.width, 240);
  EXPECT_EQ(g.height, 20);
  EXPECT_EQ(g.az_center_deg, 30.0);
  EXPECT_EQ(g.range_unit_m, 0.005);
}

TEST(Projection, PartialSweepsGetAWindowOverTheirAzimuths) {
  std::vector<TestPoint> pts;
  for (int k = 0; k < 200; ++k) pts.push_back(at(100.0 + k * 0.2, -1.0 + (k % 10) * 0.2, 10.0));
  cloud::DataExtent e;
  e.add(sweep_of(pts));
  const cloud::ProjectionConfig c = cloud::derive_projection(e, {});
  EXPECT_NEAR(c.az_center_deg, 120.0, 1.0);
  EXPECT_NEAR(c.fov_h_deg, 40.0, 1.0);
}

TEST(Projection, ContradictoryRequestsAreErrors) {
  cloud::DataExtent e;
  e.add(sweep_of(ring_sweep({1.0, 0.0, -1.0, -2.0}, 1.0, 10.0)));
  cloud::ProjectionRequest r;
  r.width = 100;
  r.resolution_h_deg = 0.5;
  EXPECT_THROW(cloud::derive_projection(e, r), ConfigError);
  r = {};
  r.rows = "diagonal";
  EXPECT_THROW(cloud::derive_projection(e, r), ConfigError);
  r = {};
  r.rows = "lasers";
  EXPECT_THROW(cloud::derive_projection(e, r, {}), ConfigError);  // no rings found
  r.height = 10;
  EXPECT_THROW(cloud::derive_projection(e, r, {1.0, 0.0, -1.0, -2.0}), ConfigError);
  r = {};
  r.fov_v_deg = -3;
  EXPECT_THROW(cloud::derive_projection(e, r), ConfigError);
}

}  // namespace
}  // namespace fovea::test

namespace fovea::test {
namespace {

TEST(Projection, ARingFieldGivesTheLaserRowsWhereElevationsOverlap) {
  // 8 lasers 0.3 deg apart whose apparent elevation spreads over 0.6 deg (as a laser offset from
  // the origin spreads it with range): the histogram shows no rings, the ring field does.
  std::string data;
  std::size_t n = 0;
  for (int laser = 0; laser < 8; ++laser) {
    for (int k = 0; k < 720; ++k) {
      const double range = 3.0 + (k % 40);
      const double el = 1.0 - 0.3 * laser + 0.6 * (k % 41) / 40.0;
      const TestPoint p = at(-179.75 + 0.5 * k, el, range);
      const float v[3] = {p.x, p.y, p.z};
      data.append(reinterpret_cast<const char*>(v), 12);
      const std::uint16_t ring = static_cast<std::uint16_t>(7 - laser);  // any numbering
      data.append(reinterpret_cast<const char*>(&ring), 2);
      ++n;
    }
  }
  const std::string text = pcd_header(n, "binary", "x y z ring", "4 4 4 2", "F F F U", "1 1 1 1") + data;
  const cloud::SweepFile f = cloud::parse_pcd(bytes(text), "rings.pcd");
  ASSERT_TRUE(f.sweep.has_ring());
  EXPECT_EQ(f.sweep.ring[0], 7);
  const std::vector<double> rows = cloud::find_laser_rows(f.sweep);
  ASSERT_EQ(rows.size(), 8u);
  // Each ring's median elevation: its base plus half the spread.
  for (int laser = 0; laser < 8; ++laser)
    EXPECT_NEAR(rows[laser], 1.3 - 0.3 * laser, 0.02) << laser;
  cloud::Sweep no_ring = f.sweep;
  no_ring.ring.clear();
  EXPECT_TRUE(cloud::find_laser_rows(no_ring).empty());

  // With rows per laser, a point goes to its ring's row, not to the row nearest its elevation.
  const std::vector<int> ring_rows = cloud::find_ring_rows(f.sweep, rows);
  ASSERT_EQ(ring_rows.size(), 8u);
  EXPECT_EQ(ring_rows[7], 0);  // laser 0 (the top) is ring 7
  EXPECT_EQ(ring_rows[4], 3);
  cloud::DataExtent e;
  e.add(f.sweep);
  cloud::ProjectionRequest rq;
  rq.rows = "lasers";
  const cloud::Projector p(cloud::derive_projection(e, rq, rows, ring_rows));
  cloud::Sweep one;
  const TestPoint q = at(0.25, 1.0, 10.0);  // nearest row by elevation: 1 (1.0 deg)
  one.points.emplace_back(q.x, q.y, q.z);
  one.ring = {4};
  cv::Point at_ring, at_elevation;
  cv::minMaxLoc(p.project(one).frame.range_m, nullptr, nullptr, nullptr, &at_ring);
  EXPECT_EQ(at_ring.y, 3);
  one.ring.clear();
  cv::minMaxLoc(p.project(one).frame.range_m, nullptr, nullptr, nullptr, &at_elevation);
  EXPECT_EQ(at_elevation.y, 1);
  EXPECT_EQ(at_elevation.x, at_ring.x);
}

TEST(Projection, ARingFieldMustHoldWholeNumbers) {
  const std::string text =
      pcd_header(1, "ascii", "x y z ring", "4 4 4 4", "F F F F", "1 1 1 1") + "1 2 3 1.5\n";
  try {
    cloud::parse_pcd(bytes(text), "r.pcd");
    ADD_FAILURE() << "no error";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("point 0 has ring 1.5"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace fovea::test
