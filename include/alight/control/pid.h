#pragma once
// Control: a PID per axis (x, y, z, yaw) in the world frame, with the horizontal errors rotated
// into the body frame by the estimated yaw (paper section 4.3; the navigation framework's
// controller, shared/ardrone2.md). The derivative acts on the estimated velocity (no kick on
// set-point changes). Outputs u = (roll, pitch, yaw, gaz) in [-1, 1]^4 with the AR.Drone's
// semantics (drone/messages.h), with saturation and anti-windup (the integral stops growing
// while its axis is saturated, and is clamped).

#include <Eigen/Core>
#include <string>

#include "alight/core/rotation.h"
#include "alight/drone/messages.h"

namespace alight {

struct PidGains {
  double kp = 0.0;       ///< per unit error (m, or deg for yaw)
  double ki = 0.0;       ///< per unit error * s
  double kd = 0.0;       ///< per unit rate (m/s, or deg/s for yaw)
  double i_limit = 0.2;  ///< |ki * integral| <= this (command units)
};

struct ControllerParams {
  PidGains xy{0.5, 0.1, 0.45, 0.1};    ///< Kp_rp 0.5 (framework), Kd 0.45 and Ki tuned in the simulator
  PidGains z{0.6, 0.02, 0.1, 0.2};      ///< Kp_gaz 0.6, Kd_gaz 0.1 (framework's Ki 0.001 ~ 0)
  PidGains yaw{0.05, 0.0, 0.0, 0.0};    ///< Kp_yaw 0.05 per degree of error
  /// The final stage (Mission: centring and descent over the pad, errors of a few cm) flies with
  /// stiffer gains. With the framework's, a 4 cm error asks for 0.25 deg of tilt and the descent
  /// from 1 m took 6 s: the drone drifted 4-6 cm off the pad meanwhile, the ring left the bottom
  /// camera's view and the mission climbed to find it again (3 times on wide seed 1001: 65 s to
  /// land). Measured with `alight eval land --no-baseline` (default gains -> these; the approach
  /// is flown as before): wide 12 from seed 1001, landing error 2.5 -> 1.6 cm, time to land
  /// 27.1 -> 20.2 s; wide 24 from 2001, 2.0 -> 2.0 cm, 25.1 -> 18.8 s; paper 30, 2.0 -> 1.9 cm
  /// (p95 4.3 -> 3.8), 19.6 -> 15.0 s; far 10, 2.3 -> 2.3 cm (p95 5.8 -> 4.6), 30.3 -> 27.0 s;
  /// 100 % on the pad in all. Kp_rp 1.0 (in every stage) was worse: p95 6.3 cm on wide 12.
  PidGains xy_fine{0.8, 0.1, 0.45, 0.1};
  PidGains z_fine{1.0, 0.02, 0.1, 0.2};
  double max_rp = 0.5;                  ///< |roll|, |pitch| command limit (fraction of max tilt)
  double max_gaz = 1.0;
  double max_yaw = 1.0;
  double max_horizontal_error_m = 1.0;  ///< errors are clipped: limits the approach speed
  double integral_zone_m = 0.25;        ///< the integrals only run this close to the set-point
  std::string validate() const;
};

/// Where the controller should hold the drone: body centre position (world, m) and yaw (rad).
struct Setpoint {
  Eigen::Vector3d p_world_m = Eigen::Vector3d::Zero();
  double yaw_rad = 0.0;
};

/// The state the controller needs (from the estimator, predicted to now + control delay).
struct ControlState {
  Eigen::Vector3d p_world_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_world_mps = Eigen::Vector3d::Zero();
  double yaw_rad = 0.0;
  double yaw_rate_radps = 0.0;
};

class PositionController {
 public:
  explicit PositionController(ControllerParams params = {});
  const ControllerParams& params() const { return params_; }
  /// One control cycle of dt seconds.
  /// fine: with the final stage's gains (xy_fine, z_fine).
  DroneCommand update(const ControlState& s, const Setpoint& sp, double dt_s, bool fine = false);
  void reset();

 private:
  ControllerParams params_;
  Eigen::Vector2d i_body_ = Eigen::Vector2d::Zero();  ///< integral of (forward, left) error, m s
  double i_z_ = 0.0;
};

}  // namespace alight
