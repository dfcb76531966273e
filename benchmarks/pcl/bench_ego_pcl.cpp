// Ego-motion side by side with PCL's ICP and GICP on the same frames: relative pose error per
// uniform frame against the true sensor pose on the moving built-in scenes, and CPU time per
// frame (this thread); then the real KITTI sweeps (no poses): the speed each estimates and the
// time per sweep restricted to the front 90 deg. Run in a Release build:
//   build/benchmarks/bench_ego_pcl [kitti-folder]   (default ../shared/real/kitti-city-1)
// PCL registers each frame to the previous one (its usual use), both downsampled by
// pcl::VoxelGrid, from the same constant-velocity guess; fovea registers to its local map.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include <pcl/filters/voxel_grid.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>
#include <pcl/registration/gicp.h>
#include <pcl/registration/icp.h>

#include "../ego/ego_frames.hpp"
#include "fovea/odometry/ego_motion.hpp"

namespace {

using namespace fovea;
using Cloud = pcl::PointCloud<pcl::PointXYZ>;

double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}

Cloud::Ptr to_cloud(const std::vector<Eigen::Vector3f>& points) {
  Cloud::Ptr cloud(new Cloud);
  cloud->reserve(points.size());
  for (const Eigen::Vector3f& p : points) cloud->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  return cloud;
}

Cloud::Ptr downsample(const Cloud::Ptr& in, float leaf) {
  pcl::VoxelGrid<pcl::PointXYZ> grid;
  grid.setInputCloud(in);
  grid.setLeafSize(leaf, leaf, leaf);
  Cloud::Ptr out(new Cloud);
  grid.filter(*out);
  return out;
}

// A frame-to-frame registration: returns world_from_sensor poses, or nullopt per rejected frame.
// The points' times from `time_s` (the simulated frames' rows; empty: all at it) reach fovea
// only: PCL registers rigid clouds.
using Estimator = std::function<std::optional<Pose>(const std::vector<Eigen::Vector3f>&,
                                                    const std::vector<float>&, double)>;

Estimator fovea_estimator(const odometry::EgoMotionConfig& config, bool verbose = false) {
  auto estimator = std::make_shared<odometry::EgoMotionEstimator>(config);
  return [estimator, verbose](const std::vector<Eigen::Vector3f>& points,
                              const std::vector<float>& offsets_s,
                              double time_s) -> std::optional<Pose> {
    const odometry::EgoMotionEstimate e = estimator->register_points(points, offsets_s, time_s);
    if (verbose && !e.pose && e.status != odometry::RegistrationStatus::first_frame) {
      std::printf("  fovea: %s (points %zu, inliers %zu, iterations %d, constraint ratio %.5f)\n",
                  odometry::to_string(e.status), e.quality.points, e.quality.inliers,
                  e.quality.iterations, e.quality.constraint_ratio);
    }
    if (!e.pose) return std::nullopt;
    return e.pose->world_from_sensor;
  };
}

template <typename Registration>
Estimator pcl_estimator(float leaf, double max_correspondence_m, int max_iterations) {
  struct State {
    Cloud::Ptr previous;
    Pose pose = Pose::Identity(), velocity = Pose::Identity();
  };
  auto state = std::make_shared<State>();
  return [=](const std::vector<Eigen::Vector3f>& points, const std::vector<float>&,
             double) -> std::optional<Pose> {
    Cloud::Ptr cloud = downsample(to_cloud(points), leaf);
    if (!state->previous) {
      state->previous = cloud;
      return state->pose;
    }
    Registration reg;
    reg.setInputSource(cloud);
    reg.setInputTarget(state->previous);
    reg.setMaxCorrespondenceDistance(max_correspondence_m);
    reg.setMaximumIterations(max_iterations);
    reg.setTransformationEpsilon(1e-8);
    Cloud aligned;
    // previous_from_current, guessed from the last step (constant velocity).
    reg.align(aligned, state->velocity.matrix().template cast<float>());
    state->previous = cloud;
    if (!reg.hasConverged()) return std::nullopt;
    Pose step(reg.getFinalTransformation().template cast<double>());
    step.linear() = Eigen::Quaterniond(step.rotation()).normalized().toRotationMatrix();
    state->velocity = step;
    state->pose = state->pose * step;
    return state->pose;
  };
}

struct Row {
  std::string method;
  bench::Summary t_mm, r_deg, ms;
  std::size_t rejected = 0;
};

// Each of frame_points(f)'s points' time from the frame's mid time, as register_frame takes
// them: row r at (r + 1/2) / height of the frame period.
std::vector<float> row_offsets(const Frame& f) {
  std::vector<float> out;
  const double period = f.end_time_s - f.start_time_s;
  for (int r = 0; r < f.height(); ++r) {
    const auto offset = static_cast<float>(period * ((r + 0.5) / f.height() - 0.5));
    for (int c = 0; c < f.width(); ++c) {
      if (f.valid(r, c)) out.push_back(offset);
    }
  }
  return out;
}

Row run_scene(const std::string& name, const bench::PosedFrames& data, Estimator estimate) {
  Row row;
  row.method = name;
  std::vector<double> t, r, ms;
  std::optional<Pose> previous;
  for (std::size_t i = 0; i < data.frames.size(); ++i) {
    const Frame& f = data.frames[i];
    const std::vector<Eigen::Vector3f> points = frame_points(f);
    const std::vector<float> offsets = row_offsets(f);
    const double t0 = thread_cpu_ms();
    const std::optional<Pose> pose =
        estimate(points, offsets, 0.5 * (f.start_time_s + f.end_time_s));
    ms.push_back(thread_cpu_ms() - t0);
    if (!pose) ++row.rejected;
    if (pose && previous) {
      const bench::StepError e =
          bench::relative_pose_error(data.truth[i - 1], data.truth[i], *previous, *pose);
      t.push_back(e.translation_mm);
      r.push_back(e.rotation_deg);
    }
    previous = pose;
  }
  ms.erase(ms.begin());  // the first frame only starts the map
  row.t_mm = bench::summarise(t);
  row.r_deg = bench::summarise(r);
  std::sort(ms.begin(), ms.end());
  row.ms = bench::summarise(ms);
  row.ms.max = ms.empty() ? 0.0 : ms[ms.size() / 2];  // reported as the median
  return row;
}

void print_row(const std::string& scene, const Row& row) {
  std::printf("| %s | %s | %.2f | %.2f | %.4f | %.4f | %zu | %.2f | %.2f |\n", scene.c_str(),
              row.method.c_str(), row.t_mm.mean, row.t_mm.rms, row.r_deg.mean, row.r_deg.rms,
              row.rejected, row.ms.max, row.ms.mean);
  std::fflush(stdout);
}

std::vector<std::vector<Eigen::Vector3f>> load_kitti(const std::string& folder, bool front_only) {
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(folder)) {
    if (entry.path().extension() == ".pcd") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  std::vector<std::vector<Eigen::Vector3f>> sweeps;
  for (const auto& file : files) {
    pcl::PointCloud<pcl::PointXYZI> cloud;
    if (pcl::io::loadPCDFile(file.string(), cloud) != 0) {
      std::fprintf(stderr, "%s: cannot read\n", file.c_str());
      continue;
    }
    std::vector<Eigen::Vector3f> points;
    for (const auto& p : cloud) {
      // Front 90 deg: |azimuth| <= 45 deg (x forward).
      if (front_only && (p.x <= 0.0f || std::abs(p.y) > p.x)) continue;
      points.emplace_back(p.x, p.y, p.z);
    }
    sweeps.push_back(std::move(points));
  }
  return sweeps;
}

void run_kitti(const std::string& folder, double min_constraint_ratio) {
  if (!std::filesystem::is_directory(folder)) {
    std::printf("KITTI sweeps: %s not found, skipped\n", folder.c_str());
    return;
  }
  // The default configuration: the voxel and thresholds scale with the sweep's ranges.
  odometry::EgoMotionConfig outdoor;
  outdoor.mode = odometry::EgoMotionMode::scan;
  outdoor.min_constraint_ratio = min_constraint_ratio;
  std::printf("\nKITTI %s (10 Hz, no poses): speed = translation per sweep x 10\n", folder.c_str());
  std::printf(
      "| window | method | sweeps | rejected | speed m/s mean | min | max | ms median | ms mean "
      "|\n|---|---|---|---|---|---|---|---|---|\n");
  for (bool front : {true, false}) {
    const auto sweeps = load_kitti(folder, front);
    std::vector<std::pair<std::string, Estimator>> methods = {
        {"fovea (scan)", fovea_estimator(outdoor, true)},
        {"PCL ICP",
         pcl_estimator<pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ>>(0.5f, 2.0, 50)},
        {"PCL GICP",
         pcl_estimator<pcl::GeneralizedIterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ>>(
             0.5f, 2.0, 50)}};
    for (auto& [name, estimate] : methods) {
      std::vector<double> speed, ms;
      std::optional<Pose> previous;
      std::size_t rejected = 0;
      for (std::size_t i = 0; i < sweeps.size(); ++i) {
        const double t0 = thread_cpu_ms();
        const std::optional<Pose> pose = estimate(sweeps[i], {}, 0.1 * static_cast<double>(i));
        if (i > 0) ms.push_back(thread_cpu_ms() - t0);
        if (!pose) ++rejected;
        if (pose && previous)
          speed.push_back(10.0 * (previous->inverse() * *pose).translation().norm());
        previous = pose;
      }
      const bench::Summary s = bench::summarise(speed);
      double lo = speed.empty() ? 0.0 : *std::min_element(speed.begin(), speed.end());
      std::sort(ms.begin(), ms.end());
      const bench::Summary m = bench::summarise(ms);
      std::printf("| %s | %s | %zu | %zu | %.2f | %.2f | %.2f | %.1f | %.1f |\n",
                  front ? "front 90 deg" : "360 deg", name.c_str(), sweeps.size(), rejected, s.mean,
                  lo, s.max, ms.empty() ? 0.0 : ms[ms.size() / 2], m.mean);
      std::fflush(stdout);
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  const std::string kitti = argc > 1 ? argv[1] : "../shared/real/kitti-city-1";
  // Optional: "kitti-only [min_constraint_ratio]" skips the built-in scenes.
  const bool kitti_only = argc > 2 && std::string(argv[2]) == "kitti-only";
  const double ratio =
      argc > 3 ? std::atof(argv[3]) : odometry::EgoMotionConfig{}.min_constraint_ratio;
  std::printf("machine: %u hardware threads; load average: ", std::thread::hardware_concurrency());
  {
    std::ifstream load("/proc/loadavg");
    std::string line;
    std::getline(load, line);
    std::printf("%s\n", line.c_str());
  }
  std::printf(
      "CPU time per frame on this thread; RPE per uniform frame against the true pose.\n\n");
  std::printf(
      "| scene | method | RPE mm mean | RPE mm rms | RPE deg mean | RPE deg rms | rejected | ms "
      "median | ms mean |\n|---|---|---|---|---|---|---|---|---|\n");
  odometry::EgoMotionConfig indoor;
  indoor.mode = odometry::EgoMotionMode::scan;
  for (const char* scene : {"robot-crossing-moving", "robot-approach-moving"}) {
    if (kitti_only) break;
    const bench::PosedFrames data = bench::uniform_frames(scene);
    print_row(scene, run_scene("fovea (scan)", data, fovea_estimator(indoor)));
    print_row(scene,
              run_scene("PCL ICP", data,
                        pcl_estimator<pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ>>(
                            0.05f, 0.2, 50)));
    print_row(
        scene,
        run_scene(
            "PCL GICP", data,
            pcl_estimator<pcl::GeneralizedIterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ>>(
                0.05f, 0.2, 50)));
  }
  run_kitti(kitti, ratio);
  return 0;
}
