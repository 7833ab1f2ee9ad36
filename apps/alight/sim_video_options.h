#pragma once
// The simulated camera link's options, shared by `alight land`, `alight eval land` and
// `alight sim`: the video codec (SensorParams::video_h264_kbps) and the drone's shadow
// (SensorParams::drone_shadow).

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cstdio>

#include "alight/sim/simulator.h"

namespace alight::cli {

struct SimVideoArgs {
  int h264_kbps = 0;          ///< SensorParams::video_h264_kbps
  double drone_shadow = 0.0;  ///< SensorParams::drone_shadow

  void apply(SensorParams& s) const {
    s.video_h264_kbps = h264_kbps;
    s.drone_shadow = drone_shadow;
  }
  /// One indented line per option in use.
  void print(std::FILE* out) const {
    if (h264_kbps > 0) fmt::print(out, "  frames through x264 at {} kbit/s and back\n", h264_kbps);
    if (drone_shadow > 0)
      fmt::print(out, "  the drone casts a shadow ({:.0f} % darker)\n", 100 * drone_shadow);
  }
};

/// --h264 KBPS, and --drone-shadow S where the command flies the pad's scene.
inline void add_sim_video_options(CLI::App* cmd, SimVideoArgs& v, bool with_drone_shadow) {
  if (with_drone_shadow)
    cmd->add_option("--drone-shadow", v.drone_shadow,
                    "simulator: the drone casts a shadow this dark (0..1) from a lamp 2.6 m up "
                    "onto the floor, "
                    "box and pad (0: none)")
        ->check(CLI::Range(0.0, 1.0))
        ->capture_default_str();
  cmd->add_option(
         "--h264", v.h264_kbps,
         "simulator: every frame through x264 at this bitrate (kbit/s) and back, as a real drone's "
         "frames arrive (0: lossless frames)")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str();
}

}  // namespace alight::cli
