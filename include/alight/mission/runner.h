#pragma once
// Flies the mission on a Drone (the simulator or a real AR.Drone 2.0, the same code path):
// every control period it spins the drone, feeds navdata to the estimator, hands the frames that
// arrived to the perception thread (landpad pipeline; forward frames also through the monocular
// SLAM), fuses the sightings and metric SLAM positions that thread has finished at their capture
// times, predicts the state to now + control delay, steps the mission and sends its command.

#include <functional>
#include <memory>
#include <vector>

#include "alight/drone/drone.h"
#include "alight/estimation/ekf.h"
#include "alight/estimation/mount_tilt.h"
#include "alight/mission/mission.h"
#include "alight/perception/pad_detector.h"
#include "alight/slam/slam.h"

namespace alight {

struct RunnerParams {
  MissionParams mission;
  EkfParams ekf;
  PadDetectorParams detector;
  double control_period_ms = 30.0;  ///< the AR.Drone wants a command at least every 30 ms
  double max_duration_s = 150.0;
  double min_match_score = 0.0;     ///< extra gate on sightings (the matcher already gates)
  /// Monocular SLAM on the forward camera (paper 4.3), fused as delayed displacement (or
  /// position) measurements while it tracks with a metric scale; off: navdata alone between pad
  /// sightings.
  bool use_slam = true;
  /// Fuse the SLAM's frame-to-frame displacements (Ekf::add_visual_displacement: the map frame's
  /// drift and rescaling never pull the absolute estimate away from the pad sightings) instead of
  /// its absolute position in odom (Ekf::add_visual_position).
  bool slam_as_displacement = true;
  slam::SlamParams slam;
  /// The forward camera's tilt against its nominal mount is estimated from the pad's normal
  /// (MountTiltEstimator, RunOutcome::front_tilt_rad); with this, and the SLAM on, its pad
  /// sightings are also fused through the corrected mount, and so reach the SLAM's scale pairs
  /// corrected. `alight eval land --envelope wide --runs 12 --seed 1001` (session 15), SLAM
  /// flights, navigation error / the SLAM's own scale error, uncorrected -> corrected:
  /// - the forward camera turned by (1, 0, -1) deg (tilt, turn, roll): 4.5 cm / 6.8 % -> 3.5 cm /
  ///   2.4 % (the true mount instead of the estimate: 4.1 cm / 5.1 %);
  /// - `--camera-misalignment-deg 1` (random, with turns the normal cannot see): 3.7 cm / 6.0 % ->
  ///   3.6 cm / 2.1 %;
  /// - mounted exactly: 3.1 cm / 2.3 % -> 3.2 cm / 3.2 % (the estimate errs by up to 0.5 deg).
  /// Without the SLAM it made the navigation worse (3.9 -> 4.9 cm mounted exactly, 5.1 -> 5.0 cm
  /// at (1, 0, -1) deg where the true mount gives 4.0 cm), so it applies to SLAM flights only.
  /// Session 17: the estimate's error mounted exactly was the pad normal's bias on thin ring
  /// bands (PadDetectorParams::ring_midline_pose): -0.3 to -1.4 deg on wide seeds 2001-2010, and
  /// `--runs 24 --seed 2001` navigated 4.0 cm with the correction, 2.6 cm without. With the pose
  /// from the band's middle: -0.18 to 0.00 deg on five of those seeds, and the correction is
  /// neutral there (3.0 cm with it, 3.1 cm without, measured with the band's middle halfway
  /// between its two detected edges).
  bool correct_front_tilt = true;
  MountTiltParams front_tilt;
  /// A real-time drone (not lockstep): the control thread asks for this many nice levels more
  /// priority for the flight (granted to root or with CAP_SYS_NICE; refused, it keeps its own),
  /// so that other programs on the ground station do not delay a command. The perception worker
  /// runs 10 levels below whatever the control thread has.
  int realtime_nice_boost = 10;
};

/// One control cycle, for logs and plots.
struct CycleRecord {
  TimeNs t_ns = 0;
  MissionState state = MissionState::kTakeoff;
  EkfEstimate estimate;      ///< what the mission flew by: the estimate for t_ns + the control delay
  EkfEstimate estimate_now;  ///< the estimate for t_ns itself (to compare with the truth at t_ns)
  Setpoint setpoint;
  DroneCommand command;
  double cycle_ms = 0.0;  ///< wall-clock time from inputs to command (perception excluded)
  int sightings = 0;
  /// The SLAM's newest tracked output, for the scale diagnostics of the evaluation (t_capture_ns
  /// < 0: none since the start or the last loss).
  struct SlamScale {
    TimeNs t_capture_ns = -1;
    int map_id = 0;
    Eigen::Vector3d c_map = Eigen::Vector3d::Zero();  ///< the forward camera's centre in the map, map units
    double slam_m_per_unit = 0.0;   ///< the SLAM's own scale estimate (SlamOutput::scale_m_per_unit)
    /// The scale the estimator applies to the SLAM's displacements now: the runner's reference
    /// scale of the map over (1 + kVisualScale); the SLAM's own one when positions are fused.
    double fused_m_per_unit = 0.0;
  } slam;
};

/// A processed frame, for key-frame pictures.
struct FrameRecord {
  const VideoFrame* frame = nullptr;
  const DetectResult* result = nullptr;
  const PadDetector* detector = nullptr;
  MissionState state = MissionState::kTakeoff;
};

/// Where one control cycle spent its CPU time on the control thread, ms, by step (in order).
struct CycleCpuProfile {
  TimeNs t_ns = 0;  ///< the cycle's time (drone clock)
  MissionState state = MissionState::kTakeoff;
  int navdata = 0, frames = 0, results = 0;  ///< messages handled in the cycle
  double navdata_ms = 0.0;  ///< EKF navdata updates, attitude history, hand-over to perception
  double collect_ms = 0.0;  ///< taking the perception results (lockstep: waiting is CPU-free)
  double submit_ms = 0.0;   ///< handing the new frames to perception (with their SLAM priors)
  double results_ms = 0.0;  ///< fusing SLAM outputs, selecting pad sightings
  double mission_ms = 0.0;  ///< the estimate for now + control delay and Mission::step
  double fuse_pad_ms = 0.0; ///< pad sightings into the EKF (replays from their capture times)
  double command_ms = 0.0;  ///< sending the command, EKF command history and advance
  double wall_ms = 0.0;     ///< the same cycle's wall-clock time (perception waits excluded)
  double total_ms() const {
    return navdata_ms + collect_ms + submit_ms + results_ms + mission_ms + fuse_pad_ms + command_ms;
  }
};

struct RunOutcome {
  bool landed = false;   ///< the mission ended on the ground after LAND
  bool aborted = false;
  std::string abort_reason;
  TimeNs t_start_ns = 0, t_end_ns = 0;
  TimeNs approach_end_ns = -1;  ///< -1: the approach never ended
  double travel_distance_m = 0.0;
  std::vector<MissionTransition> transitions;
  EkfStats ekf_stats;
  /// Control cycles: wall-clock time from the drone's inputs to the command sent (perception runs
  /// on its own thread and does not count; see mission/perception_pipeline.h).
  double max_cycle_ms = 0.0;
  /// The same cycles' CPU time on the control thread: the work itself, without the waits for a
  /// core that a loaded machine adds to the wall-clock time.
  double max_cycle_cpu_ms = 0.0;
  CycleCpuProfile slowest_cycle;  ///< the cycle with max_cycle_cpu_ms, step by step
  int control_thread_nice = 0;    ///< the control thread's nice value during the flight
  int cycles = 0, cycles_over_deadline = 0;
  /// Perception thread: wall-clock time per frame (detection + SLAM), frames dropped behind.
  double perception_ms_median = 0.0, perception_ms_max = 0.0;
  int perception_frames_dropped = 0;
  int frames = 0, frames_with_pad = 0;
  /// SLAM: forward frames tracked, frames whose position was fused, lost frames, slowest frame.
  int slam_frames = 0, slam_fused = 0, slam_lost = 0;
  double slam_max_ms = 0.0;
  slam::SlamStats slam_stats;
  /// The forward camera's misalignment estimated from the pad (MountTiltEstimator: x tilt, z
  /// roll, rad; y is not observable and 0); none before enough sightings.
  std::optional<Eigen::Vector3d> front_tilt_rad;
  double duration_s() const { return ns_to_s(t_end_ns - t_start_ns); }
};

class MissionRunner {
 public:
  MissionRunner(Drone& drone, const CameraInfo& front, const CameraInfo& bottom, RunnerParams params);

  /// Callbacks (all optional): every cycle, every processed frame, every transition, the raw inputs.
  /// on_frame runs on the perception thread (mission/perception_pipeline.h), the others on the
  /// control thread.
  std::function<void(const CycleRecord&)> on_cycle;
  std::function<void(const FrameRecord&)> on_frame;
  std::function<void(const MissionTransition&)> on_transition;
  /// Everything the drone delivered in a cycle, before it is processed (for recordings).
  std::function<void(const DroneInputs&)> on_inputs;

  RunOutcome run();
  const Ekf& ekf() const { return ekf_; }
  /// Null when RunnerParams::use_slam is off.
  const slam::MonocularSlam* slam() const { return slam_.get(); }

 private:
  EulerRpy attitude_at(TimeNs t_ns) const;
  /// Fuses a SLAM displacement (or position) into the estimator when it is tracking with a metric scale.
  void fuse_slam(const slam::SlamOutput& so, RunOutcome& out);
  int slam_map_id_ = 0;  ///< map of the last fused SLAM output (a new map restarts its scale error)
  double slam_ref_scale_ = 1.0;  ///< metres per map unit the displacements of that map are fused through
  int slam_ref_landpad_pairs_ = 0;  ///< landpad pairs in the SLAM scale slam_ref_scale_ was taken from
  CycleRecord::SlamScale slam_last_;  ///< the newest tracked SLAM output (CycleRecord::slam)
  bool slam_tracking_ = false;   ///< the last SLAM output was tracking (good or weak) in a map

  Drone& drone_;
  RunnerParams params_;
  Ekf ekf_;
  MountTiltEstimator front_tilt_;
  Mission mission_;
  PadDetector front_, bottom_;
  std::unique_ptr<slam::MonocularSlam> slam_;
  std::deque<std::pair<TimeNs, EulerRpy>> attitude_history_;  ///< navdata capture time, attitude
};

}  // namespace alight
