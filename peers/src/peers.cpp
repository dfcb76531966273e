#include "fovea/peers/peers.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <utility>

#include <opencv2/core.hpp>
#include <opencv2/video/background_segm.hpp>
#if defined(FOVEA_PEERS_HAVE_BGSEGM)
#include <opencv2/bgsegm.hpp>
#endif

#include "fovea/core/errors.hpp"

namespace fovea::peers {
namespace {

constexpr double kUnits = 255.0;  // the 8-bit value scale every input keeps (header comment)

struct Entry {
  const char* name;
  const char* description;
  bool needs_bgsegm;
};

constexpr Entry kEntries[] = {
    {"mog2",
     "cv::createBackgroundSubtractorMOG2() defaults (history 500, varThreshold 16, "
     "shadows on); CV_32F input, 255 = max range",
     false},
    {"mog2-range",
     "MOG2 tuned to range: 3-sigma threshold, variances from the range noise "
     "model (2 cm min, 10 cm initial), shadows off; CV_32F input",
     false},
    {"knn",
     "cv::createBackgroundSubtractorKNN() defaults (history 500, dist2Threshold 400, "
     "shadows on); CV_8U input, 255 = max range",
     false},
    {"knn-range",
     "KNN tuned to range: dist2Threshold = (max(3 x 2 cm, 1.5 units))^2, "
     "shadows off; CV_8U input",
     false},
    {"mog",
     "cv::bgsegm::createBackgroundSubtractorMOG() defaults (history 200, 5 mixtures); "
     "CV_8U input, 255 = max range",
     true},
    {"cnt",
     "cv::bgsegm::createBackgroundSubtractorCNT() defaults (stability 15..900, "
     "history on); CV_8U input, 255 = max range",
     true},
    {"gsoc",
     "cv::bgsegm::createBackgroundSubtractorGSOC() defaults (no motion compensation); "
     "CV_32F input in [0, 1] of max range",
     true},
};

#if defined(FOVEA_PEERS_HAVE_BGSEGM)
constexpr bool kHaveBgsegm = true;
#else
constexpr bool kHaveBgsegm = false;
#endif

bool built_in(const Entry& e) { return kHaveBgsegm || !e.needs_bgsegm; }

/// What one algorithm is given: the Mat type and the scale from metres to input values.
struct Input {
  int type = CV_32FC1;
  double per_metre = 1.0;
};

class Peer final : public PeerAttention {
 public:
  explicit Peer(const PeerConfig& config) : config_(config) {
    const double unit = kUnits / config_.max_range_m;  // input units per metre
    const std::string& a = config_.algorithm;
    if (a == "gsoc") {
      input_ = {CV_32FC1, 1.0 / config_.max_range_m};
    } else if (a == "mog" || a == "cnt" || a == "knn" || a == "knn-range") {
      input_ = {CV_8UC1, unit};
    } else {
      input_ = {CV_32FC1, unit};
    }
    start();
  }

  std::string_view name() const override { return config_.algorithm; }

  SaliencyMap process(const Frame& frame) override {
    SaliencyMap out;
    process_into(frame, out);
    return out;
  }

  void process_into(const Frame& frame, SaliencyMap& out) override {
    const auto t0 = std::chrono::steady_clock::now();
    out.frame = frame.number;
    out.row_elevation_rad = frame.row_elevation_rad;
    const std::string error = malformed(frame);
    if (!error.empty()) {
      reject(frame, out, error);
    } else {
      try {
        run(frame, out);
      } catch (const cv::Exception& e) {
        reject(frame, out, std::string("OpenCV: ") + e.what());
      }
    }
    out.compute_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  }

  void reset() override {
    ++stats_.restarts;
    start();
    held_m_.release();
  }

  PeerStats stats() const override { return stats_; }

 private:
  void start() {
    const std::string& a = config_.algorithm;
    const double unit = kUnits / config_.max_range_m;
    if (a == "mog2") {
      subtractor_ = cv::createBackgroundSubtractorMOG2();
    } else if (a == "mog2-range") {
      auto m =
          cv::createBackgroundSubtractorMOG2(static_cast<int>(config_.history_frames),
                                             config_.match_sigmas * config_.match_sigmas, false);
      const double init = config_.initial_sigma_m * unit;
      const double min = config_.min_sigma_m * unit;
      m->setVarInit(init * init);
      m->setVarMin(min * min);
      m->setVarMax(25.0 * init * init);
      subtractor_ = m;
    } else if (a == "knn") {
      subtractor_ = cv::createBackgroundSubtractorKNN();
    } else if (a == "knn-range") {
      const double d = std::max(config_.match_sigmas * config_.min_sigma_m * unit, 1.5);
      subtractor_ =
          cv::createBackgroundSubtractorKNN(static_cast<int>(config_.history_frames), d * d, false);
#if defined(FOVEA_PEERS_HAVE_BGSEGM)
    } else if (a == "mog") {
      subtractor_ = cv::bgsegm::createBackgroundSubtractorMOG();
    } else if (a == "cnt") {
      subtractor_ = cv::bgsegm::createBackgroundSubtractorCNT();
    } else if (a == "gsoc") {
      subtractor_ = cv::bgsegm::createBackgroundSubtractorGSOC();
#endif
    }
    // validate() admitted only built-in names, so subtractor_ is set here.
  }

  static std::string malformed(const Frame& f) {
    std::ostringstream s;
    const cv::Size size = f.range_m.size();
    if (f.range_m.empty()) {
      s << "range_m is empty";
    } else if (f.valid.size() != size) {
      s << "valid is " << f.valid.cols << " x " << f.valid.rows << ", range_m " << size.width
        << " x " << size.height;
    } else if (!f.missing.empty() && f.missing.size() != size) {
      s << "missing is " << f.missing.cols << " x " << f.missing.rows << ", range_m " << size.width
        << " x " << size.height;
    } else if (static_cast<int>(f.row_elevation_rad.size()) != size.height) {
      s << "row_elevation_rad has " << f.row_elevation_rad.size() << " entries for " << size.height
        << " rows";
    } else if (!f.col_azimuth_rad.empty() &&
               static_cast<int>(f.col_azimuth_rad.size()) != size.width) {
      s << "col_azimuth_rad has " << f.col_azimuth_rad.size() << " entries for " << size.width
        << " columns";
    }
    return s.str();
  }

  void reject(const Frame& frame, SaliencyMap& out, const std::string& error) {
    ++stats_.malformed_frames;
    stats_.last_error = error;
    if (frame.range_m.empty()) {
      out.saliency.release();
    } else {
      out.saliency.create(frame.range_m.size());
      out.saliency.setTo(0.0f);
    }
  }

  void run(const Frame& frame, SaliencyMap& out) {
    const cv::Size size = frame.range_m.size();
    if (held_m_.size() != size) {
      if (!held_m_.empty()) {
        ++stats_.restarts;
        start();
      }
      held_m_.create(size);
      held_m_.setTo(static_cast<float>(config_.max_range_m));
    }
    // Usable pixels: valid, not missing, finite range > 0 (the comparison is false for NaN).
    cv::compare(frame.range_m, 0.0f, usable_, cv::CMP_GT);
    cv::bitwise_and(usable_, frame.valid, usable_);
    cv::compare(usable_, 0, usable_, cv::CMP_NE);
    if (!frame.missing.empty()) {
      cv::compare(frame.missing, 0, missing_, cv::CMP_EQ);
      cv::bitwise_and(usable_, missing_, usable_);
    }
    cv::compare(frame.range_m, std::numeric_limits<float>::infinity(), finite_, cv::CMP_LT);
    cv::bitwise_and(usable_, finite_, usable_);
    frame.range_m.copyTo(held_m_, usable_);  // unusable pixels keep their last usable range
    // Near is bright: value = (max_range - range) * per_metre, clamped at 0 beyond max range.
    held_m_.convertTo(input_image_, input_.type, -input_.per_metre,
                      config_.max_range_m * input_.per_metre);
    if (input_.type == CV_32FC1) cv::max(input_image_, 0.0, input_image_);
    subtractor_->apply(input_image_, foreground_);
    ++stats_.frames;
    cv::compare(foreground_, 255, foreground_, cv::CMP_EQ);  // shadows (127) are not motion
    cv::bitwise_and(foreground_, usable_, foreground_);
    foreground_.convertTo(out.saliency, CV_32F, 1.0 / 255.0);
  }

  PeerConfig config_;
  Input input_;
  cv::Ptr<cv::BackgroundSubtractor> subtractor_;
  cv::Mat1f held_m_;     ///< last usable range per pixel, metres (max range: never usable)
  cv::Mat usable_;       ///< 255 where the pixel is usable this frame
  cv::Mat missing_;      ///< scratch
  cv::Mat finite_;       ///< scratch
  cv::Mat input_image_;  ///< what the subtractor is given
  cv::Mat foreground_;   ///< its mask
  PeerStats stats_;
};

}  // namespace

void PeerConfig::validate() const {
  bool known = false;
  std::string names;
  for (const Entry& e : kEntries) {
    if (!built_in(e)) continue;
    if (algorithm == e.name) known = true;
    names += names.empty() ? "" : ", ";
    names += e.name;
  }
  if (!known) {
    std::string why = "'" + algorithm + "' is not a peer algorithm";
    for (const Entry& e : kEntries) {
      if (algorithm == e.name) why += " built into this binary (needs opencv_contrib's bgsegm)";
    }
    throw ConfigError("peers.algorithm", why + "; valid: " + names);
  }
  require_in_half_open("peers.max_range_m", max_range_m, 0.0, 1000.0);
  require_in_range("peers.history_frames", history_frames, 1.0, 100000.0);
  require_in_half_open("peers.match_sigmas", match_sigmas, 0.0, 20.0);
  require_in_half_open("peers.min_sigma_m", min_sigma_m, 0.0, 10.0);
  require_in_half_open("peers.initial_sigma_m", initial_sigma_m, 0.0, 10.0);
}

std::vector<PeerAlgorithmInfo> peer_algorithms() {
  std::vector<PeerAlgorithmInfo> out;
  for (const Entry& e : kEntries) {
    if (built_in(e)) out.push_back({e.name, e.description});
  }
  return out;
}

std::unique_ptr<PeerAttention> make_peer(const PeerConfig& config) {
  config.validate();
  return std::make_unique<Peer>(config);
}

}  // namespace fovea::peers
