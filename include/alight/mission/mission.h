#pragma once
// The approach-and-landing mission (paper sections 4.3-4.4) as a pure state machine:
// step(inputs, t_ns) -> output. It never talks to the drone or reads a clock; the runner
// (mission/runner.h) feeds it the estimator's state, the flight state and the pad sightings of
// this cycle, and carries out the command and the actions it returns.
//
//   kTakeoff -> kSettle -> [kScan -> kSearch] -> kConfirmFront -> kTurnToPad -> [kInitMap]
//     -> kApproach -> kSwitchToBottom -> kAcquireBottom -> kCenter -> kDescend -> kLand -> kLanded
//   recovery: kAcquireBottom / kCenter / kDescend --(pad not seen)--> kRecoverClimb
//             -> kRecoverSearch --(not found)--> kAbort -> kAborted
//   anything untrustworthy (link lost, inconsistent estimate, time out) -> kAbort
//
// Positions are in the estimator's odom frame (estimation/ekf.h): z up, metres. The landing
// target puts the *bottom camera* over the pad's centre (the paper measures the landing error
// there).

#include <Eigen/Core>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "alight/camera/mount.h"
#include "alight/control/pid.h"
#include "alight/core/time.h"
#include "alight/drone/messages.h"
#include "alight/estimation/ekf.h"

namespace alight {

enum class MissionState {
  kTakeoff,
  kSettle,
  kScan,
  kSearch,
  kConfirmFront,
  kTurnToPad,
  kInitMap,
  kApproach,
  kSwitchToBottom,
  kAcquireBottom,
  kCenter,
  kDescend,
  kLand,
  kLanded,
  kRecoverClimb,
  kRecoverSearch,
  kAbort,
  kAborted,
};
const char* to_string(MissionState s);

/// A verified landpad seen in one frame (from the perception pipeline).
struct PadSighting {
  TimeNs t_capture_ns = 0;
  CameraId camera = CameraId::kFront;
  Eigen::Vector3d p_pad_in_cam = Eigen::Vector3d::Zero();  ///< m, camera frame
  double match_score = 0.0;
  double travel_distance_m = 0.0;  ///< eq. (18), forward camera only
  /// The pad's unit normal (pad -> camera side), camera frame (MountTiltEstimator's input).
  Eigen::Vector3d normal_cam = -Eigen::Vector3d::UnitZ();
};

struct MissionInputs {
  EkfEstimate estimate;  ///< predicted to now + control delay
  FlightState flight_state = FlightState::kLanded;
  bool navdata_seen = false;
  CameraId streaming_camera = CameraId::kFront;  ///< camera of the latest frame
  TimeNs last_frame_capture_ns = -1;             ///< -1: no frame yet
  std::vector<PadSighting> sightings;            ///< new this cycle
  bool link_lost = false;
  double battery_percent = 100.0;
  /// The monocular SLAM runs but has no map it tracks in (the runner's view): before the approach
  /// the mission then flies the sideways sway of kInitMap, so that the map starts (and learns its
  /// scale from the pad) while the pad is still in view. False without SLAM.
  bool slam_map_needed = false;
};

struct MissionOutput {
  DroneCommand command = DroneCommand::hover_in_place();
  bool takeoff = false;
  bool land = false;
  std::optional<CameraId> select_camera;
  /// Re-initialise the estimator's pad landmark from the next sightings (the bottom camera is far
  /// more accurate than the forward camera's estimate, which may be off by the approach's drift).
  bool reset_pad_landmark = false;
  /// Indices into MissionInputs::sightings the estimator must not fuse: forward sightings of a
  /// place the bottom camera already found no pad at (MissionParams::false_target_retries).
  std::vector<std::size_t> ignored_sightings;
  bool done = false;  ///< landed or aborted and on the ground
};

struct MissionParams {
  double settle_altitude_m = 0.5;     ///< the paper hovered at ~0.5 m to see the pad ahead
  double approach_altitude_m = 1.0;   ///< climb to 1 m on the way (paper 4.3)
  int confirm_sightings = 5;          ///< consistent forward detections before trusting the pad
  double confirm_spread_m = 0.15;     ///< max spread of their world positions ...
  double confirm_spread_rel = 0.04;   ///< ... or this fraction of the distance, if larger (far pads)
  int confirm_retries = 4;            ///< inconsistent sightings: scan on (closer) this many times
  double confirm_timeout_s = 6.0;
  /// The forward camera's vertical view is narrow: when the pad is not in view after settling,
  /// sweep the altitude down to scan_min and up to scan_max, looking for it.
  double scan_min_altitude_m = 0.3;
  double scan_max_altitude_m = 1.4;
  double scan_speed_mps = 0.15;
  /// ... and when it is still not seen, creep forward along the initial heading in steps up to
  /// this far (the user points the drone at the pad; from 3-5 m it is too small to see), m.
  double scan_forward_m = 2.4;
  double scan_forward_step_m = 0.8;
  double scan_forward_altitude_m = 1.3;  ///< high enough to look down on the pad from afar
  bool search = false;                ///< turn in place when the pad is not in view at the start
  double search_yaw_rate = 0.25;      ///< command while searching (fraction of max yaw rate)
  double search_timeout_s = 30.0;
  double settle_time_s = 1.5;
  double face_tolerance_deg = 4.0;
  /// kInitMap: a sideways sway, out by map_init_sway_m to the left of the pad's bearing and back
  /// (facing the pad all along), flown when the SLAM has no map yet at the end of kTurnToPad.
  /// The two-view initialisation needs a baseline (SlamParams::init_min_baseline_m, 0.25 m)
  /// and the sway keeps the pad in the forward camera's view, so that the map's scale is learnt
  /// from the pad sightings before the blind part of the approach. 0: no sway.
  /// Off by default: measured, it does not help yet (wide seeds 1001-1010, navigation error at
  /// the end of the approach 3.3 cm with a 0.35 m sway, 2.2 cm without): the map it starts keeps
  /// its scale through the sway, but the scale then jumps by up to 40 % once the drone flies
  /// forward (new points, little parallax), after the filter has pinned it.
  double map_init_sway_m = 0.0;
  double map_init_speed_mps = 0.2;
  double map_init_timeout_s = 10.0;
  /// The approach ends when the estimate holds the target within approach_tolerance_m for
  /// 0.2 s (and the speed and altitude tolerances), or, if the hover noise never lets it, when it
  /// is within approach_fallback_tolerance_m (at altitude) approach_fallback_s or more after it
  /// first came that close. The end is where the bottom camera takes over: with 0.05 m alone the
  /// approach stopped wherever the drone first came within 5 cm, and its true error at the end
  /// was mostly that tolerance (`alight eval land --runs 12 --envelope wide --seed 1001`: 4.8 cm
  /// with SLAM, 4.6 cm without; now 3.5 / 4.4 cm, the navigation error 3.2 / 3.8 cm, time to
  /// land 19.0 -> 21.5 s; 0.02 m without the fallback: 3.4 / 4.8 cm, 22.1 s).
  double approach_tolerance_m = 0.02;
  double approach_speed_tolerance_mps = 0.15;
  double approach_fallback_tolerance_m = 0.05;
  double approach_fallback_s = 3.0;
  double camera_switch_timeout_s = 2.5;
  double acquire_timeout_s = 1.5;
  double center_tolerance_m = 0.04;   ///< bottom camera to pad centre, horizontal
  double center_hold_s = 1.0;
  double descend_height_above_pad_m = 0.45;  ///< body height above the pad before LAND
  double land_tolerance_m = 0.025;
  double land_hold_s = 0.6;
  double lost_timeout_s = 1.2;        ///< no bottom sighting for this long: recover
  /// A target where the bottom camera never saw the pad, not even after the recovery's climb and
  /// search, was something else seen by the forward camera (a ring with another letter): the
  /// mission turns in place looking for the pad again at the settle altitude, ignoring forward
  /// sightings within false_target_radius_m of such places, at most this many times (0: abort).
  int false_target_retries = 2;
  double false_target_radius_m = 0.5;
  double recover_altitude_m = 1.6;    ///< climb to widen the bottom camera's view
  double recover_search_radius_m = 0.35;
  double recover_search_leg_s = 2.5;
  /// Rings of four legs each; ring k looks (k + 1) x the radius away, turned by 45 deg from the
  /// one before (the estimate may keep drifting while the pad is out of view).
  int recover_search_rings = 2;
  double max_pad_distance_m = 6.0;    ///< farther estimates are not trusted
  double max_pad_sigma_m = 0.25;      ///< std of the pad relative to the drone above this is not trusted
  double mission_timeout_s = 120.0;
  ArdroneMountParams mount;
  ControllerParams control;
  std::string validate() const;
};

struct MissionTransition {
  TimeNs t_ns = 0;
  MissionState from = MissionState::kTakeoff, to = MissionState::kTakeoff;
  std::string reason;
};

class Mission {
 public:
  explicit Mission(MissionParams params = {});

  MissionOutput step(const MissionInputs& in, TimeNs t_ns);

  MissionState state() const { return state_; }
  const std::vector<MissionTransition>& transitions() const { return transitions_; }
  bool aborted() const { return !abort_reason_.empty(); }
  const std::string& abort_reason() const { return abort_reason_; }
  /// The travel distance d_t (eq. 18) measured when the pad was confirmed, m.
  double confirmed_travel_distance_m() const { return confirmed_dt_m_; }
  /// The low-passed horizontal distance from the bottom camera to the pad (estimate), m.
  double centring_error_m() const { return smoothed_error_m_; }
  /// The set-point the controller is flying to (odom frame).
  const Setpoint& setpoint() const { return setpoint_; }
  /// When the approach ended (before centring); -1 if it has not.
  TimeNs approach_end_ns() const { return approach_end_ns_; }
  /// Called back whenever the state changes (for live display); may be empty.
  std::function<void(const MissionTransition&)> on_transition;

 private:
  void go(MissionState to, TimeNs t, std::string reason);
  void abort(TimeNs t, std::string reason);
  double in_state_s(TimeNs t) const { return ns_to_s(t - entered_ns_); }
  /// Body-centre set-point that puts the bottom camera over the pad at height z.
  Setpoint over_pad(const EkfEstimate& e, double z) const;
  /// Horizontal distance from the bottom camera to the pad centre (estimate), m.
  double bottom_camera_error(const EkfEstimate& e) const;
  DroneCommand fly(const MissionInputs& in, double dt_s);
  /// Starts the scan pattern from the current set-point.
  void start_scan();

  MissionParams params_;
  PositionController pid_;
  MissionState state_ = MissionState::kTakeoff;
  TimeNs entered_ns_ = 0;
  TimeNs last_step_ns_ = -1;
  bool started_ = false;
  std::vector<MissionTransition> transitions_;
  std::string abort_reason_;
  Setpoint setpoint_;
  std::vector<Eigen::Vector3d> confirm_points_;
  double confirmed_dt_m_ = 0.0;
  TimeNs last_bottom_sighting_ns_ = -1;
  TimeNs condition_since_ns_ = -1;
  TimeNs approach_end_ns_ = -1;
  TimeNs approach_near_since_ns_ = -1;  ///< first time within approach_fallback_tolerance_m
  int recover_leg_ = 0;
  std::vector<Eigen::Vector3d> false_targets_;  ///< world, m: no pad below them (see above)
  bool bottom_saw_pad_ = false;                 ///< since the approach started
  Eigen::Vector3d recover_center_ = Eigen::Vector3d::Zero();
  double smoothed_error_m_ = 1.0;    ///< low-passed bottom_camera_error
  double smoothed_speed_mps_ = 1.0;  ///< low-passed horizontal speed
  bool reset_smoothing_ = true;
  int scan_stage_ = 0;               ///< kScan: index into the scan pattern
  Eigen::Vector3d scan_origin_ = Eigen::Vector3d::Zero();
  double scan_yaw_ = 0.0;
  bool scan_started_ = false;        ///< the scan pattern's origin is set
  int confirm_retries_ = 0;          ///< failed confirmations that went back to scanning
  bool scan_ignore_sightings_ = false;  ///< after a failed confirmation: move on to the next stage first
  Eigen::Vector3d map_init_origin_ = Eigen::Vector3d::Zero();  ///< kInitMap: where the sway starts and ends
  Eigen::Vector2d map_init_left_ = Eigen::Vector2d::UnitY();  ///< kInitMap: the sway's direction (unit, odom)
  double map_init_out_m_ = 0.0;      ///< kInitMap: the set-point's offset along the sway now, m
  bool map_init_returning_ = false;  ///< kInitMap: on the way back
  /// Turns the set-point's yaw toward the pad (unless it is almost below, where the bearing is noise).
  void face_pad(const EkfEstimate& e);
  /// Goes to kApproach: the set-point over the pad at the approach altitude.
  void start_approach(const EkfEstimate& e, TimeNs t);
};

}  // namespace alight
