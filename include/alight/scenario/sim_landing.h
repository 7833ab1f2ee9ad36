#pragma once
// A whole approach and landing in the built-in simulator, judged against ground truth: the
// engine behind `alight land` (no --drone), `alight eval land` and the scenario tests.
//
// The landing error is measured as the paper does: the horizontal distance from the bottom
// camera to the pad's centre once the drone is on the ground.

#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "alight/mission/runner.h"
#include "alight/render/renderer.h"
#include "alight/render/scene.h"
#include "alight/sim/simulator.h"

namespace alight {

struct SimLandingConfig {
  std::shared_ptr<const render::Scene> scene;  ///< finalized; must have a pad
  CameraInfo front, bottom;
  SimParams sim;             ///< start state, sensors, seed
  RunnerParams runner;
  render::RenderOptions render;
};

/// Ground truth of one simulated flight, sampled every control cycle.
struct TruthCycle {
  TimeNs t_ns = 0;
  TrueDroneState truth;
  CycleRecord cycle;
};

struct SimLandingResult {
  RunOutcome outcome;
  bool landed = false;           ///< on the ground after the mission's LAND
  bool on_pad = false;           ///< landed with the bottom camera within r of the pad's centre
  bool aborted = false;
  std::string abort_reason;
  double landing_error_m = -1;   ///< bottom camera to pad centre, horizontal (on the ground)
  double approach_error_m = -1;  ///< the same at the end of the approach, before centring
  /// The navigation error at the end of the approach: the estimated horizontal position of the
  /// pad relative to the drone's body, minus the true one (world axes), m. approach_error_m is this
  /// plus where the controller had brought the drone (within the approach tolerance of the target).
  double approach_estimate_error_m = -1;
  /// The same navigation error at the last cycle of the approach that fused a front-camera pad
  /// sighting, m: what the estimate knew when the pad left the view (the part dead reckoning starts from).
  double last_sighting_estimate_error_m = -1;
  /// How far the drone flew (horizontally, true positions) from that cycle to the end of the approach, m.
  double blind_distance_m = -1;
  /// The SLAM's scale at the end of the approach against the truth's, over the last kScaleMoveM
  /// the forward camera truly moved while the SLAM tracked it in one map (within kScaleMaxSpanS):
  /// the scale the estimator applied to the SLAM's displacements (CycleRecord::SlamScale::
  /// fused_m_per_unit) and the SLAM's own estimate, as relative errors (estimate / true - 1).
  /// NaN: no SLAM, or too little motion. Blind, the navigation error grows by about this times
  /// the distance flown.
  double approach_slam_scale_error = std::numeric_limits<double>::quiet_NaN();
  double approach_slam_own_scale_error = std::numeric_limits<double>::quiet_NaN();
  static constexpr double kScaleMoveM = 0.3;
  static constexpr double kScaleMaxSpanS = 8.0;
  double final_error_m = -1;     ///< the same at the end of the run, whatever happened
  double duration_s = 0;
  bool touched_down_off_pad = false;  ///< on the ground but not on the pad
};

/// Callbacks for live display and reports (all optional).
struct SimLandingObserver {
  std::function<void(const MissionTransition&)> on_transition;
  std::function<void(const TruthCycle&)> on_cycle;
  std::function<void(const FrameRecord&, const Simulator&)> on_frame;
  std::function<void(const DroneInputs&)> on_inputs;  ///< the drone's raw inputs of each cycle
};

/// The simulated world the commands fly in: a scene and the shipped AR.Drone 2.0 calibrations.
struct SimWorld {
  std::string scene_path;
  std::shared_ptr<const render::Scene> scene;
  CameraInfo front, bottom;
};
/// `scene` is a scene file or a shipped scene's name (room, cluttered). With require_pad, a scene
/// without a landpad is an error. Errors are one line naming the file.
Result<SimWorld> load_sim_world(const std::string& scene, bool require_pad);

SimLandingResult fly_sim_landing(const SimLandingConfig& config, const SimLandingObserver& observer = {});

/// Horizontal distance from the bottom camera to the pad's centre (truth).
double bottom_camera_pad_error(const Simulator& sim, const render::Scene& scene);

/// The paper's set-up: start 1.2 m behind the pad (on the ground, facing it), settle at 0.5 m.
SimLandingConfig paper_setup(std::shared_ptr<const render::Scene> scene, const CameraInfo& front,
                             const CameraInfo& bottom, std::uint64_t seed);

}  // namespace alight
