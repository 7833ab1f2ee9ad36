#pragma once
// The state estimator: an extended Kalman filter in the spirit of the paper's navigation
// framework (tum_ardrone), with the synchronisation of delayed measurements that the paper
// says its system lacked.
//
// Frames: the estimator's world frame "odom" is z up, origin at the drone's position when the
// filter starts (z = height above the floor, from the sonar), yaw 0 along the drone's initial
// heading. Body frame FLU, attitude ZYX (core/rotation.h). Metres, seconds, radians.
//
// Delays: every measurement is fused at its capture time. The filter keeps a committed "base"
// state at t_base, the commands sent (each takes effect control_delay after it was sent) and
// the measurements not yet committed, sorted by capture time. estimate(t) copies the base,
// fuses the pending measurements in time order while predicting between them with the motion
// model driven by the commands, and predicts on to t (callers ask for now + control delay).
// Measurements older than the commit horizon are folded into the base for good; one that
// arrives older than the base is dropped and counted.
//
// State (constexpr index table below): position, velocity (world), roll, pitch, yaw, yaw rate,
// the landpad's centre in the world (a landmark, initialised from its first observation), and
// the bias of the optical-flow velocities (body frame; a per-flight constant on the AR.Drone,
// observable whenever the pad or the SLAM pins the position, so that the drift it causes stops
// once it is learnt, e.g. while the pad is out of view during a recovery), the position clone
// of the visual displacements and their scale error.

#include <Eigen/Core>
#include <array>
#include <deque>
#include <optional>
#include <string>
#include <vector>

#include "alight/camera/camera_model.h"
#include "alight/camera/mount.h"
#include "alight/core/rotation.h"
#include "alight/core/time.h"
#include "alight/drone/messages.h"

namespace alight {

namespace ekf_index {
constexpr int kPos = 0;      ///< x, y, z (world, m)
constexpr int kVel = 3;      ///< vx, vy, vz (world, m/s)
constexpr int kRoll = 6;     ///< rad
constexpr int kPitch = 7;    ///< rad (positive nose down)
constexpr int kYaw = 8;      ///< rad (CCW)
constexpr int kYawRate = 9;  ///< rad/s
constexpr int kPad = 10;     ///< pad centre x, y, z (world, m)
constexpr int kFlowBias = 13;  ///< optical-flow velocity bias, body x (forward), y (left), m/s
/// The drone's position (world, m) at the last visual displacement's time: a stochastic clone,
/// so that a SLAM displacement p(t1) - p(t0) is one measurement of the state with the right
/// correlations (never an absolute position in the SLAM's drifting map frame).
constexpr int kClone = 15;
/// Relative scale error of the visual displacements: measured = (1 + k) * true (unitless). The
/// SLAM's metric scale comes from navdata pairs; the pad sightings correct it here.
constexpr int kVisualScale = 18;
constexpr int kSize = 19;
}  // namespace ekf_index

using EkfVector = Eigen::Matrix<double, ekf_index::kSize, 1>;
using EkfMatrix = Eigen::Matrix<double, ekf_index::kSize, ekf_index::kSize>;

/// The estimator's belief of the drone's behaviour (the paper framework's model; see
/// sim/flight_model.h for the equations). Kept separate from the simulator's truth on purpose.
struct MotionModelParams {
  double attitude_rate_per_s = 10.0;  ///< c3
  double yaw_rate_rate_per_s = 10.0;  ///< c5
  double vz_rate_per_s = 1.4;         ///< c7
  double drag_per_s = 0.58;           ///< c1
  double thrust_speed_mps = 17.8;     ///< c2
  double max_tilt_rad = deg2rad(12.0);
  double max_yaw_rate_radps = deg2rad(100.0);
  double max_vz_mps = 0.7;
  double hover_velocity_gain = 0.35;  ///< on-board hover: tilt per m/s
};

struct EkfParams {
  MotionModelParams model;
  double control_delay_ms = 25.0;     ///< a command sent at t acts from t + this
  double commit_horizon_ms = 400.0;   ///< measurements older than this are committed
  double max_step_ms = 5.0;           ///< prediction sub-step
  // Process noise (continuous, per sqrt(s)).
  double accel_noise_mps2 = 0.6;
  double vz_accel_noise_mps2 = 0.4;
  double attitude_noise_rad = 0.05;
  double yaw_rate_noise_radps2 = 0.3;
  double pad_drift_m = 0.0;           ///< the pad does not move
  double flow_bias_walk_mps = 0.002;  ///< random walk of the flow bias, m/s per sqrt(s)
  double flow_bias_initial_mps = 0.03;  ///< prior std of the flow bias (per axis)
  double visual_scale_walk = 0.01;      ///< random walk of the visual scale error, per sqrt(s)
  double visual_scale_initial = 0.05;   ///< prior std of the visual scale error
  // Measurement noise (std).
  double attitude_meas_rad = deg2rad(0.3);
  double yaw_meas_rad = deg2rad(1.0);
  double velocity_meas_mps = 0.08;
  double sonar_meas_m = 0.02;
  double sonar_jump_m = 0.07;         ///< a step larger than this is a change of ground below
  /// Pad observation noise: std = pad_meas_base_m + pad_meas_rel * distance, along and across the
  /// line of sight (depth is worse: times pad_depth_factor).
  double pad_meas_base_m = 0.005;
  double pad_meas_rel = 0.01;
  double pad_depth_factor = 2.0;
  /// Fuse each measurement at its capture time (true) or, as the paper's system did, at its
  /// arrival time (false; kept to measure what the synchronisation buys).
  bool compensate_delays = true;
  double gate_chi2_3dof = 16.3;       ///< 99.9 % for 3 dof
  double gate_chi2_2dof = 13.8;
  double gate_chi2_1dof = 10.8;
  std::string validate() const;
};

/// What the mission and the controller read.
struct EkfEstimate {
  TimeNs t_ns = 0;
  Eigen::Vector3d p_world_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_world_mps = Eigen::Vector3d::Zero();
  EulerRpy attitude_rad;
  double yaw_rate_radps = 0.0;
  bool pad_known = false;
  Eigen::Vector3d pad_world_m = Eigen::Vector3d::Zero();
  Eigen::Matrix3d pad_cov = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d pos_cov = Eigen::Matrix3d::Identity();
  /// Covariance of pad - p (what the mission flies by; the absolute pad and drone positions may
  /// both be uncertain while their difference is well known).
  Eigen::Matrix3d pad_rel_cov = Eigen::Matrix3d::Identity();
  Eigen::Vector2d flow_bias_body_mps = Eigen::Vector2d::Zero();  ///< estimated, body x/y
  double ground_offset_m = 0.0;  ///< height of what is below (floor 0, box top)
  double visual_scale_error = 0.0;  ///< the visual displacements' relative scale error (kVisualScale)
  /// The pad centre relative to the drone's body centre, world axes (pad - p).
  Eigen::Vector3d pad_rel_world() const { return pad_world_m - p_world_m; }
};

struct EkfStats {
  int navdata_fused = 0, sonar_fused = 0, pad_fused = 0, visual_fused = 0;
  int visual_displacements_fused = 0, visual_chains_started = 0;
  int gated = 0, too_old = 0, ground_jumps = 0;
};

class Ekf {
 public:
  explicit Ekf(EkfParams params = {});

  const EkfParams& params() const { return params_; }
  bool initialized() const { return initialized_; }
  /// Starts the filter at t with a first navdata message (sets the odom frame).
  void initialize(const NavdataMessage& first);

  /// Records a command as sent at t_sent_ns (it acts from t_sent + control_delay).
  void add_command(TimeNs t_sent_ns, const DroneCommand& u);
  void add_navdata(const NavdataMessage& m);
  /// The pad centre seen by a camera at t_capture: p_pad_in_cam (camera frame, m).
  void add_pad_observation(TimeNs t_capture_ns, TimeNs t_arrival_ns, const CameraMount& mount,
                           const Eigen::Vector3d& p_pad_in_cam);
  /// A visual-odometry / SLAM position in its own frame (already scaled to metres and aligned to
  /// odom by the caller), with its std; for the SLAM issue.
  void add_visual_position(TimeNs t_capture_ns, const Eigen::Vector3d& p_odom_m, double std_m);
  /// A visual-odometry / SLAM displacement of the body, d_odom_m = p(t_capture) - p(t_from)
  /// (odom axes, metres through the SLAM's current scale), with its std per axis. The filter
  /// fuses it against its own position clone of t_from (states kClone) and the scale error
  /// (kVisualScale), then clones the position at t_capture for the next one. t_from_ns < 0 (or a
  /// t_from that is not the clone's time: a measurement was lost) only starts a new chain;
  /// new_scale_std > 0 also restarts the scale error at 0 with this std (a new map).
  void add_visual_displacement(TimeNs t_capture_ns, TimeNs t_from_ns, const Eigen::Vector3d& d_odom_m, double std_m,
                               double new_scale_std = 0.0);

  /// Commits old measurements (call once per control cycle with the current time).
  void advance(TimeNs now_ns);
  /// The state at t (usually now + control delay), with every pending measurement fused.
  EkfEstimate estimate(TimeNs t_ns) const;
  const EkfStats& stats() const { return stats_; }
  /// Forgets the pad landmark (e.g. after a recovery decided it was wrong).
  void reset_pad();

 private:
  struct Filter {
    TimeNs t_ns = 0;
    EkfVector x = EkfVector::Zero();
    EkfMatrix P = EkfMatrix::Identity();
    bool pad_initialized = false;
    double ground_offset_m = 0.0;
    int sonar_jump_votes = 0;
    double sonar_jump_sum = 0.0;
    double velocity_innovation_power = 0.0;  ///< running mean of the flow innovations^2, (m/s)^2
    TimeNs clone_t_ns = -1;  ///< time of the position clone (kClone), -1: none
  };
  struct Measurement {
    enum class Kind { kNavdata, kPad, kVisual, kVisualDisplacement } kind;
    TimeNs t_ns;
    NavdataMessage nav;
    CameraMount mount;
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    double std_m = 0.0;
    TimeNs t_from_ns = -1;        ///< kVisualDisplacement: start of the displacement
    double new_scale_std = 0.0;   ///< kVisualDisplacement: restart the scale error with this std
  };
  struct TimedCommand {
    TimeNs t_effective_ns;
    DroneCommand u;
  };

  void predict(Filter& f, TimeNs t_ns) const;
  EkfVector derivative(const EkfVector& x, const DroneCommand& u) const;
  const DroneCommand& command_at(TimeNs t_ns) const;
  void fuse(Filter& f, const Measurement& m, EkfStats& st) const;
  void fuse_navdata(Filter& f, const NavdataMessage& m, EkfStats& st) const;
  void fuse_pad(Filter& f, const Measurement& m, EkfStats& st) const;
  void fuse_visual_displacement(Filter& f, const Measurement& m, EkfStats& st) const;
  template <int M>
  bool update(Filter& f, const Eigen::Matrix<double, M, 1>& innovation,
              const Eigen::Matrix<double, M, ekf_index::kSize>& H,
              const Eigen::Matrix<double, M, M>& R, double gate, EkfStats& st) const;

  EkfParams params_;
  bool initialized_ = false;
  double yaw_offset_rad_ = 0.0;  ///< navdata yaw at start (the odom frame's yaw 0)
  Filter base_;
  std::deque<Measurement> pending_;  ///< sorted by capture time, all >= base_.t_ns
  std::deque<TimedCommand> commands_;
  EkfStats stats_;
  mutable EkfStats replay_stats_;
};

}  // namespace alight
