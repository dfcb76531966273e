#include <cstdio>
#include <memory>

#include "commands.hpp"
#include "fovea/io/range_sequence.hpp"
#include "recording.hpp"

namespace fovea::app {
namespace {

void run_info(const std::string& folder, bool recover) {
  if (is_mcap_path(folder)) return print_mcap_info(folder, recover);
  const io::RangeSequenceReader reader(folder);
  // summarize() reads every frame, so a sequence that passes here is valid as a whole.
  const io::SequenceSummary s = io::summarize(reader);
  const io::SequenceMeta& m = s.meta;
  std::printf("%s: valid range sequence (%s)\n", folder.c_str(), m.format.c_str());
  std::printf("  name          %s\n", m.name.c_str());
  if (!m.description.empty()) std::printf("  description   %s\n", m.description.c_str());
  std::printf("  frames        %u at %.3g Hz (%.2f s)\n", m.frames, m.frame_rate_hz,
              m.frames / m.frame_rate_hz);
  std::printf("  image         %d x %d, range unit %g m, max range %g m\n", m.width, m.height,
              m.range_unit_m, m.max_range_m);
  if (m.projection == io::Projection::spherical) {
    std::printf("  projection    spherical %g x %g deg, centre az %g el %g deg\n", m.fov_h_deg,
                m.fov_v_deg, m.az_center_deg, m.el_center_deg);
  } else {
    std::printf("  projection    pinhole fx %g fy %g cx %g cy %g (field %.1f x %.1f deg)\n", m.fx,
                m.fy, m.cx, m.cy, m.fov_h_deg, m.fov_v_deg);
  }
  std::printf("  camera        %s\n", m.camera_motion.c_str());
  std::printf("  intensity     %s\n", s.has_intensity ? "yes" : "no");
  std::printf("  ground truth  %u of %u frames, %llu moving-object pixels\n", s.frames_with_truth,
              m.frames, static_cast<unsigned long long>(s.moving_pixels));
  std::printf("  line files    %u frames with unevenly spaced rows\n", s.frames_with_lines);
  std::printf("  poses         %s\n", s.has_poses ? "yes (poses.txt)" : "no");
  std::printf("  returns       %.1f%% of pixels; range %.3f .. %.3f m, mean %.3f m\n",
              100.0 * s.valid_share, s.range_min_m, s.range_max_m, s.range_mean_m);
}

}  // namespace

void add_info_command(CLI::App& app) {
  auto folder = std::make_shared<std::string>();
  auto recover = std::make_shared<bool>(false);
  auto* cmd = app.add_subcommand("info", "validate a range sequence (every file) or an MCAP recording and summarise it");
  cmd->add_option("folder", *folder, "range-sequence folder or FILE.mcap")->required();
  cmd->add_flag("--recover", *recover,
                "MCAP: read a recording that was not closed up to its last complete record");
  cmd->callback([folder, recover] { run_info(*folder, *recover); });
}

}  // namespace fovea::app
