#include "fovea/receiver/receiver.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <utility>

#include "fovea/core/errors.hpp"

namespace fovea::receiver {
namespace {

// Nearest active sample to each column centre for one sweep direction. The active azimuths are
// monotonic along the line (decreasing left to right, increasing right to left), so a binary
// search over them sorted by azimuth finds the two candidates around each centre.
std::vector<int> nearest_samples(const ScanGeometry& geometry, bool left_to_right,
                                 const std::vector<double>& column_azimuth_rad) {
  struct Candidate {
    double azimuth_rad;
    int index;
  };
  const int first = geometry.first_active_sample();
  const int active = geometry.active_samples_per_line();
  std::vector<Candidate> by_azimuth;
  by_azimuth.reserve(static_cast<std::size_t>(active));
  for (int k = first; k < first + active; ++k) {
    by_azimuth.push_back({geometry.sample_azimuth_rad(k, left_to_right), k});
  }
  std::sort(by_azimuth.begin(), by_azimuth.end(),
            [](const Candidate& a, const Candidate& b) { return a.azimuth_rad < b.azimuth_rad; });

  std::vector<int> table;
  table.reserve(column_azimuth_rad.size());
  for (const double az : column_azimuth_rad) {
    const auto above =
        std::lower_bound(by_azimuth.begin(), by_azimuth.end(), az,
                         [](const Candidate& c, double value) { return c.azimuth_rad < value; });
    if (above == by_azimuth.begin()) {
      table.push_back(above->index);
    } else if (above == by_azimuth.end()) {
      table.push_back(std::prev(above)->index);
    } else {
      const auto below = std::prev(above);
      // Ties go to the larger azimuth (`above`), whatever the sweep direction.
      table.push_back(az - below->azimuth_rad < above->azimuth_rad - az ? below->index
                                                                        : above->index);
    }
  }
  return table;
}

// True when `m` can be written in place as a rows x cols image: its own continuous buffer of
// the right size and type, not shared with any other cv::Mat and not user-owned memory.
bool reusable(const cv::Mat& m, int rows, int cols, int type) {
  return m.u != nullptr && m.u->refcount == 1 && m.isContinuous() && m.rows == rows &&
         m.cols == cols && m.type() == type && m.dims == 2;
}

// Gives `m` a private rows x cols buffer: keeps it when reusable, else takes `spare` when that
// is reusable, else allocates. Never writes into a buffer someone else still holds.
template <typename T>
void prepare(cv::Mat_<T>& m, cv::Mat_<T>& spare, int rows, int cols) {
  const int type = cv::traits::Type<T>::value;
  if (reusable(m, rows, cols, type)) return;
  m.release();
  if (reusable(spare, rows, cols, type)) {
    m = std::move(spare);
    spare.release();
    return;
  }
  m.create(rows, cols);
}

// Keeps an image the frame does not need as a spare (when it is private), leaving `m` empty.
template <typename T>
void stash(cv::Mat_<T>& m, cv::Mat_<T>& spare) {
  if (m.u != nullptr && m.u->refcount == 1 && spare.empty()) spare = std::move(m);
  m.release();
}

}  // namespace

void ReceiverConfig::validate() const { require_in_range("receiver.width", width, 0, 20000); }

FrameAssembler::FrameAssembler(const ScanGeometry& geometry, const ReceiverConfig& config)
    : geometry_(geometry) {
  config.validate();
  width_ = config.width > 0 ? config.width : geometry_.active_samples_per_line();
  column_azimuth_rad_.resize(static_cast<std::size_t>(width_));
  const double fov = geometry_.fov_h_rad();
  for (int c = 0; c < width_; ++c) {
    column_azimuth_rad_[static_cast<std::size_t>(c)] = 0.5 * fov - (c + 0.5) * fov / width_;
  }
  column_sample_[0] = nearest_samples(geometry_, true, column_azimuth_rad_);
  column_sample_[1] = nearest_samples(geometry_, false, column_azimuth_rad_);
  for (int d = 0; d < 2; ++d) {
    sample_uses_[d].assign(static_cast<std::size_t>(geometry_.samples_per_line()), 0);
    for (const int k : column_sample_[d]) ++sample_uses_[d][static_cast<std::size_t>(k)];
  }
  line_direction_.assign(static_cast<std::size_t>(geometry_.lines_per_frame()), 0);
  const auto slots = static_cast<std::size_t>(geometry_.lines_per_frame()) *
                     static_cast<std::size_t>(geometry_.samples_per_line());
  slots_.resize(slots);
  have_.assign(slots, 0);
}

void FrameAssembler::begin(const ScanInfo& info) {
  info_ = info;  // copy-assignment keeps the plan vector's capacity
  open_ = true;
  any_truth_ = false;
  rejected_in_frame_ = 0;
  covered_cells_ = 0;
  std::memset(have_.data(), 0, have_.size());
  for (std::size_t l = 0; l < line_direction_.size(); ++l) {
    line_direction_[l] = geometry_.sweeps_left_to_right(info_.frame, static_cast<int>(l)) ? 0 : 1;
  }
}

void FrameAssembler::add(std::span<const Sample> samples) {
  if (!open_) {
    rejected_ += samples.size();
    rejected_in_frame_ += samples.size();
    return;
  }
  const auto frame32 = static_cast<std::uint32_t>(info_.frame);
  const int lines =
      std::min(geometry_.lines_per_frame(), static_cast<int>(info_.plan.elevation_rad.size()));
  const int first = geometry_.first_active_sample();
  const int end = first + geometry_.active_samples_per_line();
  const auto per_line = static_cast<std::size_t>(geometry_.samples_per_line());
  // Locals, not members, in the loop: the byte stores below may alias anything, which would
  // make the compiler reload every member on every sample.
  std::uint8_t* const have = have_.data();
  Slot* const slots = slots_.data();
  const std::uint8_t* const direction = line_direction_.data();
  const int* const uses[2] = {sample_uses_[0].data(), sample_uses_[1].data()};
  std::size_t covered = covered_cells_;
  bool any_truth = any_truth_;
  std::uint64_t rejected = 0;
  const auto active = static_cast<unsigned>(end - first);
  constexpr float kMaxFinite = std::numeric_limits<float>::max();
  for (const Sample& s : samples) {
    const bool valid = s.valid;
    // One test for the common case; `!(x <= max)` is also true for NaN.
    const bool placed =
        s.frame == frame32 && s.line < lines && static_cast<unsigned>(s.index - first) < active;
    const bool insane = valid && !(s.range_m > 0.0f && s.range_m <= kMaxFinite &&
                                   std::abs(s.intensity) <= kMaxFinite);
    const std::size_t slot = s.line * per_line + s.index;
    if (!placed || insane || have[slot]) {  // a duplicate loses: the first copy wins
      ++rejected;
      continue;
    }
    have[slot] = 1;
    covered += static_cast<std::size_t>(uses[direction[s.line]][s.index]);
    Slot& d = slots[slot];
    d.range_m = valid ? s.range_m : 0.0f;
    d.intensity = valid ? s.intensity : 0.0f;
    d.valid = valid ? 255 : 0;
    d.truth = !s.has_truth ? kTruthUnknown : s.truth_moving ? kTruthMoving : kTruthBackground;
    d.object = s.has_truth ? s.truth_object : kNoObject;
    any_truth |= s.has_truth;
  }
  covered_cells_ = covered;
  any_truth_ = any_truth;
  rejected_ += rejected;
  rejected_in_frame_ += rejected;
}

template <bool kTruth, bool kMissing>
void FrameAssembler::fill_images(Frame& out, int rows, int lines) const {
  const int cols = width_;
  const auto per_line = static_cast<std::size_t>(geometry_.samples_per_line());
  for (int r = 0; r < rows; ++r) {
    float* range = out.range_m.ptr<float>(r);
    float* intensity = out.intensity.ptr<float>(r);
    std::uint8_t* valid = out.valid.ptr<std::uint8_t>(r);
    std::uint8_t* truth = kTruth ? out.truth.ptr<std::uint8_t>(r) : nullptr;
    std::int16_t* object = kTruth ? out.truth_object.ptr<std::int16_t>(r) : nullptr;
    std::uint8_t* missing = kMissing ? out.missing.ptr<std::uint8_t>(r) : nullptr;
    if (r >= lines) {  // a plan line the scanner has no line for: never measured
      std::fill_n(range, cols, 0.0f);
      std::fill_n(intensity, cols, 0.0f);
      std::fill_n(valid, cols, std::uint8_t{0});
      if constexpr (kTruth) std::fill_n(truth, cols, kTruthUnknown);
      if constexpr (kTruth) std::fill_n(object, cols, kNoObject);
      if constexpr (kMissing) std::fill_n(missing, cols, std::uint8_t{255});
      continue;
    }
    const int* table = column_sample_[line_direction_[static_cast<std::size_t>(r)]].data();
    const std::size_t base = static_cast<std::size_t>(r) * per_line;
    const Slot* slots = slots_.data() + base;
    const std::uint8_t* have = have_.data() + base;
    for (int c = 0; c < cols; ++c) {
      const int k = table[c];
      const Slot& s = slots[k];
      const bool arrived = have[k] != 0;
      range[c] = arrived ? s.range_m : 0.0f;
      intensity[c] = arrived ? s.intensity : 0.0f;
      valid[c] = arrived ? s.valid : std::uint8_t{0};
      if constexpr (kTruth) truth[c] = arrived ? s.truth : kTruthUnknown;
      if constexpr (kTruth) object[c] = arrived ? s.object : kNoObject;
      if constexpr (kMissing) missing[c] = arrived ? 0 : 255;
    }
  }
}

Frame FrameAssembler::finish(Frame reuse) {
  open_ = false;
  Frame out = std::move(reuse);
  const int rows = static_cast<int>(info_.plan.elevation_rad.size());
  const int cols = width_;
  const int lines = std::min(rows, geometry_.lines_per_frame());

  out.number = info_.frame;
  out.kind = info_.kind;
  out.plan = info_.plan;
  out.plan_fallback = info_.plan_fallback;
  out.instant = info_.instant;
  out.start_time_s = info_.start_time_s;
  out.end_time_s = info_.start_time_s + geometry_.frame_period_s();
  out.row_elevation_rad.assign(info_.plan.elevation_rad.begin(), info_.plan.elevation_rad.end());
  out.col_azimuth_rad.assign(column_azimuth_rad_.begin(), column_azimuth_rad_.end());
  out.odometry = info_.odometry;

  cv::Mat1f no_spare_f;
  cv::Mat1b no_spare_b;
  prepare(out.range_m, no_spare_f, rows, cols);
  prepare(out.intensity, no_spare_f, rows, cols);
  prepare(out.valid, no_spare_b, rows, cols);

  // add() counted the cells its samples cover, so the truth and missing images are prepared
  // only when needed without a counting pass.
  const std::size_t missing =
      static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols) - covered_cells_;
  out.missing_samples = missing;
  out.complete = missing == 0;
  if (any_truth_) {
    prepare(out.truth, spare_truth_, rows, cols);
    prepare(out.truth_object, spare_truth_object_, rows, cols);
  } else {
    stash(out.truth, spare_truth_);
    stash(out.truth_object, spare_truth_object_);
  }
  if (!out.complete) {
    prepare(out.missing, spare_missing_, rows, cols);
  } else {
    stash(out.missing, spare_missing_);
  }
  if (any_truth_ && !out.complete) {
    fill_images<true, true>(out, rows, lines);
  } else if (any_truth_) {
    fill_images<true, false>(out, rows, lines);
  } else if (!out.complete) {
    fill_images<false, true>(out, rows, lines);
  } else {
    fill_images<false, false>(out, rows, lines);
  }
  return out;
}

Frame assemble(const ScanGeometry& geometry, const ScannedFrame& scanned,
               const ReceiverConfig& config) {
  FrameAssembler assembler(geometry, config);
  assembler.begin(scanned.info);
  assembler.add(scanned.samples);
  return assembler.finish();
}

}  // namespace fovea::receiver
