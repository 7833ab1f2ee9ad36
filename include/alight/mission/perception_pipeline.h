#pragma once
// The vision half of the mission loop, off the control thread: the landpad pipeline on every
// frame and the monocular SLAM on the forward frames run on a worker thread, so that a slow
// frame (a SLAM relocalisation, a saturated machine) never delays a command. The control loop
// submits what the drone delivered and collects what is done; every result carries its frame's
// capture time, and the estimator fuses it there (estimation/ekf.h), so the pipeline's latency
// costs accuracy only through the prediction, not through misplaced measurements.
//
// Two ways to collect:
// - real time (a real drone): collect() takes what is ready and never waits; when the worker
//   falls behind, the oldest waiting frames are dropped (and counted), never the navdata.
// - lockstep (the simulator, whose time only moves when the loop spins it): collect() first
//   waits for everything submitted before; the loop collects before it submits the new frames,
//   so a frame's results are used exactly one control cycle (30 ms) after it arrived, as on the
//   real drone, whatever the machine's load; flights stay deterministic.
//
// The worker runs at a lower scheduling priority than the control thread (worker_nice_increment).

#include <Eigen/Geometry>
#include <condition_variable>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "alight/core/rotation.h"
#include "alight/core/time.h"
#include "alight/drone/messages.h"
#include "alight/mission/mission.h"
#include "alight/perception/pad_detector.h"
#include "alight/slam/slam.h"

namespace alight {

/// One frame to process, with what the control thread knew at its arrival.
struct PerceptionJob {
  VideoFrame frame;
  EulerRpy attitude_at_capture;  ///< navdata attitude nearest the capture time (for the pose)
  /// The estimator's body pose in odom at the capture time (anchors the SLAM map); forward frames.
  std::optional<Eigen::Isometry3d> prior_T_odom_body;
  MissionState mission_state = MissionState::kTakeoff;  ///< at arrival (for reports)
};

/// What the worker made of one frame.
struct PerceptionResult {
  VideoFrame frame;
  DetectResult detect;
  std::optional<slam::SlamOutput> slam;  ///< forward frames with the SLAM on
  MissionState mission_state = MissionState::kTakeoff;
  TimeNs t_submitted_ns = 0;             ///< control clock at submission
  double processing_ms = 0.0;            ///< wall-clock time the worker spent on the frame
};

struct PerceptionPipelineParams {
  bool lockstep = false;
  /// Real time: frames waiting beyond this many are dropped, oldest first (30 fps: 2 frames are
  /// 66 ms of video, already more than the loop can use).
  int max_waiting_frames = 2;
  /// The worker's nice value above the control thread's (the SLAM's mapping threads inherit it):
  /// on a busy machine the scheduler runs the control cycle first, and perception falls behind
  /// (drops frames on a real link) rather than delaying a command. 0 leaves it equal.
  int worker_nice_increment = 10;
};

struct PerceptionStats {
  int frames_processed = 0, frames_dropped = 0;
  double processing_ms_max = 0.0;
  std::vector<double> processing_ms;  ///< every frame's time, for medians
};

class PerceptionPipeline {
 public:
  /// slam may be null (SLAM off). The detectors and the SLAM are used by the worker only.
  PerceptionPipeline(PadDetector& front, PadDetector& bottom, slam::MonocularSlam* slam,
                     PerceptionPipelineParams params);
  ~PerceptionPipeline();
  PerceptionPipeline(const PerceptionPipeline&) = delete;
  PerceptionPipeline& operator=(const PerceptionPipeline&) = delete;

  /// Navdata for the SLAM's motion priors, in arrival order (kept in order with the frames).
  void submit_navdata(const std::vector<NavdataMessage>& navdata);
  void submit(PerceptionJob job, TimeNs t_now_ns);
  /// The results finished since the last call, in submission order (see the header comment).
  std::vector<PerceptionResult> collect();
  /// Called on the worker thread after each frame (reports); it does not delay the control loop.
  std::function<void(const PerceptionResult&, const PadDetector&)> on_result;

  PerceptionStats stats() const;

 private:
  struct Work {
    std::vector<NavdataMessage> navdata;  ///< navdata-only work when job is empty
    std::optional<PerceptionJob> job;
    TimeNs t_submitted_ns = 0;
  };
  void worker();

  PadDetector& front_;
  PadDetector& bottom_;
  slam::MonocularSlam* slam_;
  PerceptionPipelineParams params_;
  mutable std::mutex mu_;
  std::condition_variable work_cv_, idle_cv_;
  std::deque<Work> queue_;
  std::vector<PerceptionResult> done_;
  bool busy_ = false, stop_ = false;
  PerceptionStats stats_;
  std::thread thread_;
};

}  // namespace alight
