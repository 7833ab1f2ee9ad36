#pragma once
// Flies the mission on a Drone (the simulator or a real AR.Drone 2.0, the same code path):
// every control period it spins the drone, feeds navdata to the estimator, runs the landpad
// pipeline on the frames that arrived, fuses the sightings at their capture time, predicts the
// state to now + control delay, steps the mission and sends its command. Forward frames also go
// through the monocular SLAM, whose metric positions the estimator fuses at their capture time.

#include <functional>
#include <memory>
#include <vector>

#include "alight/drone/drone.h"
#include "alight/estimation/ekf.h"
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
  /// Monocular SLAM on the forward camera (paper 4.3), fused as a delayed position measurement
  /// while it tracks with a metric scale; off: navdata alone between pad sightings.
  bool use_slam = true;
  slam::SlamParams slam;
};

/// One control cycle, for logs and plots.
struct CycleRecord {
  TimeNs t_ns = 0;
  MissionState state = MissionState::kTakeoff;
  EkfEstimate estimate;
  Setpoint setpoint;
  DroneCommand command;
  double cycle_ms = 0.0;  ///< wall-clock processing time of this cycle
  int sightings = 0;
};

/// A processed frame, for key-frame pictures.
struct FrameRecord {
  const VideoFrame* frame = nullptr;
  const DetectResult* result = nullptr;
  const PadDetector* detector = nullptr;
  MissionState state = MissionState::kTakeoff;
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
  double max_cycle_ms = 0.0;
  int cycles = 0, cycles_over_deadline = 0;
  int frames = 0, frames_with_pad = 0;
  /// SLAM: forward frames tracked, frames whose position was fused, lost frames, slowest frame.
  int slam_frames = 0, slam_fused = 0, slam_lost = 0;
  double slam_max_ms = 0.0;
  slam::SlamStats slam_stats;
  double duration_s() const { return ns_to_s(t_end_ns - t_start_ns); }
};

class MissionRunner {
 public:
  MissionRunner(Drone& drone, const CameraInfo& front, const CameraInfo& bottom, RunnerParams params);

  /// Callbacks (all optional): every cycle, every processed frame, every transition, the raw inputs.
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
  void track_slam(const VideoFrame& f, RunOutcome& out);

  Drone& drone_;
  RunnerParams params_;
  Ekf ekf_;
  Mission mission_;
  PadDetector front_, bottom_;
  std::unique_ptr<slam::MonocularSlam> slam_;
  std::deque<std::pair<TimeNs, EulerRpy>> attitude_history_;  ///< navdata capture time, attitude
};

}  // namespace alight
