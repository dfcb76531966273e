// Parity of the optimised background model (row kernels over struct-of-arrays planes, labels,
// branch-free selects) with a plain per-pixel reference written here from the algorithm's
// description (background_model.hpp, background_attention.hpp), in the same float arithmetic.
// Same formulas in the same order without fast-math give bit-identical results, so the test
// demands exact equality of every saliency map and of the learnt model.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <optional>
#include <random>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "fovea/attention/background_attention.hpp"
#include "fovea/receiver/receiver.hpp"
#include "fovea/sensor/scanner.hpp"
#include "fovea/sensor/scenes.hpp"
#include "synthetic.hpp"

namespace fovea::attention {
namespace {

using testing::add_noise;
using testing::default_grid;
using testing::Grid;
using testing::make_frame;
using testing::wall_range;

// The heuristics' fixed parts, as background_attention.cpp's constants.
struct Fixed {
  bool use_odometry = true, closer_farther = true, component_filter = true;
  bool odometry_carries_model = true, odometry_search = true, odometry_search_directed = true;
  bool odometry_search_keeps_accepted = true, scene_motion = true, slivers_attach = true;
  bool noise_teaches_variance = false;
  int odometry_search_max_cols = 4, odometry_search_max_rows = 2, min_component_rows = 1;
  int min_attach_rows = 3;
  double farther_rate = 0.5, scene_relearn_rate = 1.0, max_component_share = 0.25;
  double min_fill = 0.15, fast_relearn_rate = 0.5;
};

// The reference: one struct per pixel, one decision per pixel, one switch per update. Assumes
// well-formed frames on one grid.
class Reference {
 public:
  explicit Reference(const BackgroundModelConfig& c) : c_(c) {}

  cv::Mat1f process(const Frame& f) {
    const int h = f.height(), w = f.width();
    if (pixels_.empty()) pixels_.assign(static_cast<std::size_t>(h) * w, Pixel{});
    const float match = static_cast<float>(c_.match_sigmas);
    const float min_sigma = static_cast<float>(c_.min_sigma_m);
    const float initial_var = static_cast<float>(c_.initial_sigma_m * c_.initial_sigma_m);
    const float history = static_cast<float>(c_.history_frames);
    const float inv_scale = static_cast<float>(1.0 / c_.saliency_scale_sigmas);
    const float tolerance = static_cast<float>(c_.odometry_tolerance_m);
    const bool halting = c_.heuristics && k_.closer_farther;
    const bool components = c_.heuristics && k_.component_filter;
    const float carry_noise = static_cast<float>(0.1 * c_.min_sigma_m);
    if (previous_kind_.empty()) previous_kind_.assign(pixels_.size(), Kind::invalid);

    // Step 2's motion: current^-1 * previous, both valid poses.
    std::optional<Pose> current;
    if (f.odometry && is_valid_pose(f.odometry->world_from_sensor)) {
      current = f.odometry->world_from_sensor;
    }
    std::optional<Pose> motion;
    if (current && previous_) motion = current->inverse() * *previous_;
    previous_ = current;
    const bool use_odometry = motion && c_.heuristics && k_.use_odometry;
    Eigen::Matrix3f rot = Eigen::Matrix3f::Identity();
    Eigen::Vector3f trans = Eigen::Vector3f::Zero();
    if (use_odometry) {
      rot = motion->linear().cast<float>();
      trans = motion->translation().cast<float>();
    }

    // Step 2's prediction of every model pixel (valid this frame or not), from its mean before
    // any carry: the model point p = mean * ray moved by R, t, and its match band.
    std::vector<float> predicted(pixels_.size(), 0.0f), band(pixels_.size(), -1.0f);
    if (use_odometry) {
      for (int i = 0; i < h; ++i) {
        for (int j = 0; j < w; ++j) {
          const std::size_t k = static_cast<std::size_t>(i) * w + j;
          const Pixel& p = pixels_[k];
          if (p.n == 0.0f) continue;
          const double az = f.col_azimuth_rad[static_cast<std::size_t>(j)];
          const double el = f.row_elevation_rad[static_cast<std::size_t>(i)];
          const float ca = static_cast<float>(std::cos(az)), sa = static_cast<float>(std::sin(az));
          const float ce = static_cast<float>(std::cos(el)), se = static_cast<float>(std::sin(el));
          float q[3];
          for (int a = 0; a < 3; ++a) {
            q[a] = ce * (rot(a, 0) * ca + rot(a, 1) * sa) + se * rot(a, 2);
          }
          const float px = p.mean * q[0] + trans.x();
          const float py = p.mean * q[1] + trans.y();
          const float pz = p.mean * q[2] + trans.z();
          predicted[k] = std::sqrt(px * px + py * py + pz * pz);
          band[k] = tolerance + match * std::max(std::sqrt(p.var), min_sigma);
        }
      }
    }

    std::vector<Kind> kind(pixels_.size(), Kind::invalid);
    std::vector<bool> seed(pixels_.size(), false);  // step 5: slivers may attach here
    cv::Mat1b mask(h, w, std::uint8_t{0});
    int valid = 0, learnt = 0, foreground = 0, farther = 0;
    for (int i = 0; i < h; ++i) {
      for (int j = 0; j < w; ++j) {
        const std::size_t k = static_cast<std::size_t>(i) * w + j;
        const float r = f.range_m(i, j);
        const bool ok = f.valid(i, j) != 0 && (f.missing.empty() || f.missing(i, j) == 0) &&
                        std::isfinite(r) && r > 0.0f;
        if (!ok) continue;
        ++valid;
        Pixel& p = pixels_[k];
        if (p.n == 0.0f) {  // step 1: no model yet
          kind[k] = Kind::learnt;
          ++learnt;
          continue;
        }
        const float d = r - p.mean;
        const float threshold = match * std::max(std::sqrt(p.var), min_sigma);
        const bool candidate = std::fabs(d) > threshold;
        if (use_odometry) {  // step 2 at the pixel itself
          if (candidate && std::fabs(r - predicted[k]) < tolerance + threshold) {
            kind[k] = Kind::camera;
            continue;
          }
          if (k_.odometry_carries_model) {  // the background is carried along
            const bool moved = std::fabs(predicted[k] - p.mean) > carry_noise;
            p.mean = predicted[k];
            if (!candidate) {
              kind[k] = moved ? Kind::carried : Kind::match;
              continue;
            }
          }
        }
        if (!candidate) {
          kind[k] = Kind::match;
          continue;
        }
        if (!halting || d < 0.0f) {  // step 3
          kind[k] = Kind::foreground;
          mask(i, j) = 255;
          ++foreground;
        } else {
          kind[k] = Kind::farther;
          ++farther;
        }
      }
    }

    // Step 2's neighbourhood test on the candidates left: the window from the motion's
    // first-order displacement of the point at the nearer range, towards its source.
    if (use_odometry && k_.odometry_search && foreground + farther > 0) {
      const Eigen::AngleAxisd aa(motion->linear());
      const Eigen::Vector3d wd = aa.angle() * aa.axis();
      const float wx = static_cast<float>(wd.x()), wy = static_cast<float>(wd.y()),
                  wz = static_cast<float>(wd.z());
      const float tx = trans.x(), ty = trans.y(), tz = trans.z();
      const double col_pitch = (f.col_azimuth_rad.back() - f.col_azimuth_rad.front()) / (w - 1.0);
      const double row_pitch =
          (f.row_elevation_rad.back() - f.row_elevation_rad.front()) / (h - 1.0);
      const float rows_per_rad = static_cast<float>(1.0 / row_pitch);
      // Half-size for a displacement of `px` pixels, and the directed extent [lo, hi].
      const auto reach = [](float px, int cap) {
        if (px < 1e-3f) return 0;
        return px < static_cast<float>(cap) ? static_cast<int>(std::ceil(px)) : cap;
      };
      const auto extent = [&](float shift, int cap, int& lo, int& hi) {
        const int n = reach(std::fabs(shift), cap);
        lo = -n;
        hi = n;
        if (k_.odometry_search_directed && shift > 0.0f) hi = 0;
        if (k_.odometry_search_directed && shift < 0.0f) lo = 0;
      };
      for (int i = 0; i < h; ++i) {
        const double el = f.row_elevation_rad[static_cast<std::size_t>(i)];
        const float ce = static_cast<float>(std::cos(el)), se = static_cast<float>(std::sin(el));
        const float cols_per_rad = static_cast<float>(1.0 / (col_pitch * std::cos(el)));
        for (int j = 0; j < w; ++j) {
          const std::size_t k = static_cast<std::size_t>(i) * w + j;
          if (kind[k] != Kind::foreground && kind[k] != Kind::farther) continue;
          if (k_.odometry_search_keeps_accepted && previous_kind_[k] == Kind::accepted) continue;
          const double az = f.col_azimuth_rad[static_cast<std::size_t>(j)];
          const float ca = static_cast<float>(std::cos(az)), sa = static_cast<float>(std::sin(az));
          const float r = f.range_m(i, j);
          const float rho = std::min(r, pixels_[k].mean);
          const float w_az = -wx * sa + wy * ca;
          const float w_el = -wx * se * ca - wy * se * sa + wz * ce;
          const float t_az = -tx * sa + ty * ca;
          const float t_el = -tx * se * ca - ty * se * sa + tz * ce;
          int c_lo, c_hi, r_lo, r_hi;
          extent((w_el + t_az / rho) * cols_per_rad, k_.odometry_search_max_cols, c_lo, c_hi);
          extent((t_el / rho - w_az) * rows_per_rad, k_.odometry_search_max_rows, r_lo, r_hi);
          bool found = false;
          for (int a = std::max(0, i + r_lo); a <= std::min(h - 1, i + r_hi); ++a) {
            for (int b = std::max(0, j + c_lo); b <= std::min(w - 1, j + c_hi); ++b) {
              const std::size_t n = static_cast<std::size_t>(a) * w + b;
              found = found || std::fabs(r - predicted[n]) < band[n];
            }
          }
          if (!found) continue;
          (kind[k] == Kind::foreground ? foreground : farther) -= 1;
          kind[k] = Kind::camera;
          mask(i, j) = 0;
        }
      }
    }

    const int modelled = valid - learnt;
    const bool scene = c_.heuristics && k_.scene_motion && modelled > 0 &&
                       foreground + farther > c_.scene_motion_share * modelled;  // step 4
    if (!components) {  // every foreground pixel is accepted (not salient on a scene frame)
      for (Kind& k : kind) k = k == Kind::foreground ? Kind::accepted : k;
    } else if (!scene && foreground > 0) {  // step 5
      // Slivers: the mask opened by a horizontal line of min_component_cols, then by a vertical
      // one of min_component_rows (outside the image is background): "on a run at least that
      // long".
      cv::Mat1b solid = mask.clone();
      if (c_.min_component_cols > 1 || k_.min_component_rows > 1) {  // size before shape
        cv::Mat1i first;
        cv::Mat first_stats, first_centroids;
        cv::connectedComponentsWithStats(mask, first, first_stats, first_centroids, 8, CV_32S);
        for (int i = 0; i < h; ++i) {
          for (int j = 0; j < w; ++j) {
            const int l = first(i, j);
            if (l == 0 || first_stats.at<int>(l, cv::CC_STAT_AREA) >= c_.min_component_pixels) {
              continue;
            }
            kind[static_cast<std::size_t>(i) * w + j] = Kind::noise;
            solid(i, j) = 0;
          }
        }
      }
      const cv::Mat1b sized = solid.clone();
      const auto open = [&](cv::Size line) {
        if (line.area() <= 1) return;
        // Erosion anchored at the line's first cell, dilation at its last: the opening for any
        // length. (morphologyEx uses one anchor for both, off centre for an even length, and
        // its opening comes out shifted by a pixel.)
        const cv::Mat element = cv::getStructuringElement(cv::MORPH_RECT, line);
        cv::erode(solid, solid, element, cv::Point(0, 0), 1, cv::BORDER_CONSTANT, cv::Scalar(0));
        cv::dilate(solid, solid, element, cv::Point(line.width - 1, line.height - 1), 1,
                   cv::BORDER_CONSTANT, cv::Scalar(0));
      };
      open({c_.min_component_cols, 1});
      open({1, k_.min_component_rows});
      cv::Mat1i labels;
      cv::Mat stats, centroids;
      cv::connectedComponentsWithStats(solid, labels, stats, centroids, 8, CV_32S);
      for (int i = 0; i < h; ++i) {
        for (int j = 0; j < w; ++j) {
          if (sized(i, j) != 0 && solid(i, j) == 0) {
            kind[static_cast<std::size_t>(i) * w + j] = Kind::sliver;
            continue;
          }
          const int l = labels(i, j);
          if (l == 0) continue;
          const double area = stats.at<int>(l, cv::CC_STAT_AREA);
          const double box = static_cast<double>(stats.at<int>(l, cv::CC_STAT_WIDTH)) *
                             stats.at<int>(l, cv::CC_STAT_HEIGHT);
          Kind& k = kind[static_cast<std::size_t>(i) * w + j];
          if (area < c_.min_component_pixels) {
            k = Kind::noise;
          } else if (area > k_.max_component_share * h * w || area < k_.min_fill * box) {
            k = Kind::misclassified;
          } else {
            k = Kind::accepted;
            seed[static_cast<std::size_t>(i) * w + j] =
                stats.at<int>(l, cv::CC_STAT_HEIGHT) >= k_.min_attach_rows;
          }
        }
      }
      // Slivers touching a seed (a pixel of an accepted component min_attach_rows tall, or a
      // sliver that joined one) join it, until nothing changes.
      for (bool grew = k_.slivers_attach; grew;) {
        grew = false;
        for (int i = 0; i < h; ++i) {
          for (int j = 0; j < w; ++j) {
            Kind& k = kind[static_cast<std::size_t>(i) * w + j];
            if (k != Kind::sliver) continue;
            for (int a = std::max(0, i - 1); a <= std::min(h - 1, i + 1) && k == Kind::sliver;
                 ++a) {
              for (int b = std::max(0, j - 1); b <= std::min(w - 1, j + 1); ++b) {
                if (!seed[static_cast<std::size_t>(a) * w + b]) continue;
                k = Kind::accepted;
                seed[static_cast<std::size_t>(i) * w + j] = true;
                grew = true;
                break;
              }
            }
          }
        }
      }
      for (Kind& k : kind) k = k == Kind::sliver ? Kind::misclassified : k;
    }

    cv::Mat1f saliency(h, w, 0.0f);
    for (int i = 0; i < h; ++i) {
      for (int j = 0; j < w; ++j) {
        const std::size_t k = static_cast<std::size_t>(i) * w + j;
        Pixel& p = pixels_[k];
        const float r = f.range_m(i, j);
        if (kind[k] == Kind::invalid) continue;
        if (kind[k] == Kind::learnt) {
          p = Pixel{r, initial_var, 1.0f};
          continue;
        }
        const float default_rate = 1.0f / std::min(p.n + 1.0f, history);
        float a = 0.0f;
        bool gain = false;
        switch (kind[k]) {  // step 6's rates
          case Kind::match:
            a = default_rate;
            gain = true;
            break;
          case Kind::noise:
            a = default_rate;
            gain = k_.noise_teaches_variance;
            break;
          case Kind::carried:
            a = default_rate;
            break;
          case Kind::accepted:
            a = halting ? 0.0f : default_rate;
            gain = !halting;
            break;
          case Kind::farther:
            a = static_cast<float>(k_.farther_rate);
            break;
          case Kind::misclassified:
            a = static_cast<float>(k_.fast_relearn_rate);
            break;
          case Kind::camera:
            a = 1.0f;
            break;
          default:
            break;
        }
        if (scene && kind[k] != Kind::camera) {
          a = static_cast<float>(k_.scene_relearn_rate);
          gain = false;
        }
        const float d = r - p.mean;
        p.mean = p.mean + a * d;
        if (gain) p.var = p.var + a * (d * d - p.var);
        p.n = std::min(p.n + (a > 0.0f ? 1.0f : 0.0f), history);
        if (kind[k] != Kind::accepted || scene) continue;
        const float e = r - p.mean;  // step 7, against the updated model
        const float deviation = halting ? std::max(-e, 0.0f) : std::fabs(e);
        const float z = deviation / std::max(std::sqrt(p.var), min_sigma);
        saliency(i, j) = std::min(std::max((z - match) * inv_scale, 0.0f), 1.0f);
      }
    }
    previous_kind_ = kind;
    return saliency;
  }

  cv::Mat1f mean(int h, int w) const {
    cv::Mat1f m(h, w);
    for (int k = 0; k < h * w; ++k) m(k / w, k % w) = pixels_[static_cast<std::size_t>(k)].mean;
    return m;
  }

  cv::Mat1f sigma(int h, int w) const {
    cv::Mat1f m(h, w);
    for (int k = 0; k < h * w; ++k) {
      m(k / w, k % w) = std::sqrt(pixels_[static_cast<std::size_t>(k)].var);
    }
    return m;
  }

 private:
  enum class Kind {
    invalid,
    learnt,
    match,
    carried,
    camera,
    foreground,
    farther,
    accepted,
    noise,
    misclassified,
    sliver
  };
  struct Pixel {
    float mean = 0.0f, var = 0.0f, n = 0.0f;
  };
  BackgroundModelConfig c_;
  const Fixed k_{};
  std::vector<Pixel> pixels_;
  std::vector<Kind> previous_kind_;
  std::optional<Pose> previous_;
};

// A busy sequence: warm-up, a moving box, specks, a sliver, a panel taken away, drop-outs and
// missing cells, then the sensor driving and turning with odometry, a NaN pose and a jolt.
std::vector<Frame> busy_sequence() {
  const Grid grid = default_grid();
  std::mt19937 rng(7);
  std::vector<Frame> frames;
  const cv::Rect panel(300, 30, 80, 30);
  for (int k = 0; k < 70; ++k) {
    Pose pose = Pose::Identity();
    if (k >= 40) {
      pose.translation() = Eigen::Vector3d(0.05 * (k - 39), 0.01 * (k - 39), 0.0);
      pose.linear() = Eigen::AngleAxisd(0.004 * (k - 39), Eigen::Vector3d::UnitZ()).matrix();
    }
    const Pose seen = k >= 60 ? pose * testing::translation(0.4) : pose;  // jolt at 60
    cv::Mat1f r = wall_range(grid, 6.0, seen);
    add_noise(r, rng, 0.012);
    if (k < 30) {
      cv::Mat1f part = r(panel);
      part -= 1.0f;
    }
    if (k >= 25) {
      r(cv::Rect(50 + 5 * (k - 25), 20, 40, 30)).setTo(3.0f);
      r(cv::Rect(68 + 5 * (k - 25), 12, 2, 8)).setTo(3.0f);  // a thin post on the box
    }
    for (int s = 0; s < 6; ++s) {
      cv::Mat1f speck = r(cv::Rect(20 + 70 * s, 5 + (k * 7 + s * 13) % 70, 2, 2));
      speck -= 0.8f;
    }
    if (k == 35) {
      for (int t = 0; t < 50; ++t) r(10 + t / 2, 250 + t) = 2.0f;
    }
    Frame f = make_frame(grid, static_cast<std::uint64_t>(k), r, pose);
    if (k == 50) f.odometry->world_from_sensor.translation().x() = std::nan("");
    if (k % 9 == 4) f.valid(cv::Rect(150, 40, 60, 20)).setTo(0);
    if (k % 7 == 3) {
      f.missing = cv::Mat1b(r.size(), std::uint8_t{0});
      f.missing(cv::Rect(60, 50, 100, 10)).setTo(255);
      f.range_m(cv::Rect(60, 50, 100, 10)).setTo(std::numeric_limits<float>::quiet_NaN());
      f.complete = false;
    }
    frames.push_back(std::move(f));
  }
  return frames;
}

// Runs the frames through the reference and through every build of the optimised kernels this
// CPU runs (KernelBuild: the SSE2 baseline always, AVX2 and AVX-512 where the CPU has them),
// and demands identical saliency maps, model means and model sigmas on every frame; `sum` (if
// given) receives the widest build's counts summed over the frames. Returns the reference's
// total saliency.
double expect_parity_on(const std::vector<Frame>& frames, BackgroundModelConfig c,
                        BackgroundFrameCounts* sum = nullptr) {
  std::vector<std::unique_ptr<BackgroundAttention>> builds;
  for (const KernelBuild build : {KernelBuild::avx512, KernelBuild::avx2, KernelBuild::baseline}) {
    if (!kernel_build_available(build)) continue;
    c.kernels = build;
    builds.push_back(make_background_attention(c));
    EXPECT_EQ(builds.back()->stats().kernels, to_string(build));
  }
  Reference reference(c);
  double salient_sum = 0.0;
  BackgroundFrameCounts total;  // what the optimised side did
  for (const Frame& f : frames) {
    const cv::Mat1f expected = reference.process(f);
    const cv::Mat1f expected_mean = reference.mean(f.height(), f.width());
    const cv::Mat1f expected_sigma = reference.sigma(f.height(), f.width());
    for (const auto& optimised : builds) {
      const std::string_view build = optimised->stats().kernels;
      const SaliencyMap got = optimised->process(f);
      EXPECT_EQ(cv::norm(got.saliency, expected, cv::NORM_INF), 0.0)
          << build << " frame " << f.number;
      EXPECT_EQ(cv::norm(optimised->background_range_m(), expected_mean, cv::NORM_INF), 0.0)
          << build << " frame " << f.number;
      EXPECT_EQ(cv::norm(optimised->background_sigma_m(), expected_sigma, cv::NORM_INF), 0.0)
          << build << " frame " << f.number;
      if (::testing::Test::HasFailure()) return salient_sum;
    }
    const BackgroundFrameCounts& last = builds.front()->stats().last;
    total.neighbourhood += last.neighbourhood;
    total.slivers += last.slivers;
    total.slivers_attached += last.slivers_attached;
    total.accepted += last.accepted;
    salient_sum += cv::sum(expected)[0];
  }
  if (sum) *sum = total;
  return salient_sum;
}

void expect_parity(const BackgroundModelConfig& c, BackgroundFrameCounts* sum = nullptr) {
  static const std::vector<Frame> frames = busy_sequence();
  EXPECT_GT(expect_parity_on(frames, c, sum), 1000.0);  // the sequence exercises saliency
}

// Real frames: uniform frames 0, 2, .. of a built-in scene as the simulated scanner and the
// receiver produce them (noise, dropouts, mixed pixels, missing cells, odometry).
std::vector<Frame> scene_frames(const char* scene_name, int count) {
  const sensor::SceneSpec scene = sensor::make_builtin_scene(scene_name);
  sensor::SimulatedScanner scanner(scene.world, ScannerConfig{}, scene.noise, scene.odometry);
  std::vector<Frame> out;
  for (int f = 0; f < 2 * count; f += 2) {
    out.push_back(receiver::assemble(scanner.geometry(),
                                     scanner.scan(static_cast<std::uint64_t>(f), nullptr)));
  }
  return out;
}

// Random frames: every pixel a random range, some pixels jumping nearer or farther per frame
// (random components of every size and shape), random dropouts and missing cells, and a small
// random sensor motion with odometry on every frame.
std::vector<Frame> random_frames(int count) {
  const Grid grid = default_grid(97, 41);
  std::mt19937 rng(23);
  std::uniform_real_distribution<float> base(2.0f, 9.0f), jump(-1.5f, 1.5f), unit(0.0f, 1.0f);
  cv::Mat1f scene(grid.height, grid.width);
  for (auto& r : scene) r = base(rng);
  std::vector<Frame> frames;
  Pose pose = Pose::Identity();
  for (int k = 0; k < count; ++k) {
    cv::Mat1f r = scene.clone();
    const float share = k % 5 == 4 ? 0.5f : 0.03f;  // now and then a frame of scene motion
    for (auto& v : r) {
      if (unit(rng) < share) v = std::max(0.3f, v + jump(rng));
    }
    for (int b = 0; b < 12; ++b) {  // blocks of 1 x 1 to 16 x 8 pixels jump together
      const int w = 1 + static_cast<int>(rng() % 16), h = 1 + static_cast<int>(rng() % 8);
      const cv::Rect block(static_cast<int>(rng() % (grid.width - w)),
                           static_cast<int>(rng() % (grid.height - h)), w, h);
      cv::Mat1f part = r(block);
      part = cv::max(part + jump(rng) * 2.0f, 0.3f);
    }
    add_noise(r, rng, 0.012);
    pose.translation() += Eigen::Vector3d(0.01 * unit(rng), 0.005 * unit(rng), 0.0);
    pose.linear() =
        pose.linear() * Eigen::AngleAxisd(0.002 * unit(rng), Eigen::Vector3d::UnitZ()).matrix();
    Frame f = make_frame(grid, static_cast<std::uint64_t>(k), r, pose);
    for (auto& v : f.valid) v = unit(rng) < 0.03f ? 0 : v;
    if (k % 3 == 1) {
      f.missing = cv::Mat1b(r.size(), std::uint8_t{0});
      for (auto& v : f.missing) v = unit(rng) < 0.05f ? 255 : 0;
    }
    frames.push_back(std::move(f));
  }
  return frames;
}

TEST(BackgroundParity, RealFramesOfStaticAndMovingScenes) {
  for (const char* scene : {"0", "2", "4"}) {
    SCOPED_TRACE(scene);
    const std::vector<Frame> frames = scene_frames(scene, 24);
    BackgroundFrameCounts sum;
    const double salient = expect_parity_on(frames, BackgroundModelConfig{}, &sum);
    EXPECT_GT(salient, 10.0);  // the robot (or the arm) was found: the salient path ran
    EXPECT_GT(sum.accepted, 100);
    BackgroundModelConfig plain;
    plain.heuristics = false;
    expect_parity_on(frames, plain);
  }
}

TEST(BackgroundParity, RandomFrames) {
  const std::vector<Frame> frames = random_frames(40);
  BackgroundFrameCounts sum;
  EXPECT_GT(expect_parity_on(frames, BackgroundModelConfig{}, &sum), 1.0);
  EXPECT_GT(sum.accepted, 100);
  BackgroundModelConfig c;
  c.min_component_pixels = 3;
  c.min_component_cols = 5;
  expect_parity_on(frames, c);
  c.heuristics = false;
  expect_parity_on(frames, c);
}

TEST(BackgroundParity, DefaultHeuristics) {
  BackgroundFrameCounts sum;
  expect_parity(BackgroundModelConfig{}, &sum);
  // The neighbourhood test, the sliver cut and the attachment all had work to do.
  EXPECT_GT(sum.neighbourhood, 100);
  EXPECT_GT(sum.slivers, 10);
  EXPECT_GT(sum.slivers_attached, 10);
}

TEST(BackgroundParity, WithoutHeuristics) {
  BackgroundModelConfig c;
  c.heuristics = false;
  expect_parity(c);
}

TEST(BackgroundParity, ShorterHistoryTighterTolerance) {
  BackgroundModelConfig c;
  c.history_frames = 20.0;
  c.odometry_tolerance_m = 0.02;
  c.scene_motion_share = 0.5;
  expect_parity(c);
}

// A short history: after a few frames every modelled pixel has learnt history_frames samples,
// so the update runs its rows without the per-pixel division (rate 1 / history); a fractional
// history saturates the sample count at a non-integer value.
TEST(BackgroundParity, MatureModelShortAndFractionalHistory) {
  for (const double history : {10.0, 12.5}) {
    SCOPED_TRACE(history);
    BackgroundModelConfig c;
    c.history_frames = history;
    expect_parity(c);  // with the saliency guard
    c.heuristics = false;
    static const std::vector<Frame> frames = busy_sequence();
    expect_parity_on(frames, c);  // the plain model soon learns the box: little saliency
  }
}

TEST(BackgroundParity, EvenSliverLengths) {
  BackgroundModelConfig c;
  c.min_component_cols = 4;  // the run test against an opening anchored for even lengths
  BackgroundFrameCounts sum;
  expect_parity(c, &sum);
  EXPECT_GT(sum.slivers, 10);
}

}  // namespace
}  // namespace fovea::attention
