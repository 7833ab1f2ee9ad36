#include "alight/control/pid.h"

#include <algorithm>
#include <cmath>

namespace alight {

std::string ControllerParams::validate() const {
  for (const PidGains* g : {&xy, &z, &yaw, &xy_fine, &z_fine}) {
    if (g->kp < 0 || g->ki < 0 || g->kd < 0 || g->i_limit < 0) return "PID gains must not be negative";
  }
  if (!(max_rp > 0 && max_rp <= 1 && max_gaz > 0 && max_gaz <= 1 && max_yaw > 0 && max_yaw <= 1))
    return "command limits must be in (0, 1]";
  if (!(max_horizontal_error_m > 0)) return "max_horizontal_error_m must be positive";
  return {};
}

PositionController::PositionController(ControllerParams params) : params_(params) {}

void PositionController::reset() {
  i_body_.setZero();
  i_z_ = 0.0;
}

DroneCommand PositionController::update(const ControlState& s, const Setpoint& sp, double dt, bool fine) {
  const auto& P = params_;
  const PidGains& gxy = fine ? P.xy_fine : P.xy;
  const PidGains& gz = fine ? P.z_fine : P.z;
  // Horizontal error, clipped, rotated into the body's heading frame (forward, left).
  Eigen::Vector2d e_world = (sp.p_world_m - s.p_world_m).head<2>();
  if (e_world.norm() > P.max_horizontal_error_m) e_world *= P.max_horizontal_error_m / e_world.norm();
  const double c = std::cos(s.yaw_rad), sn = std::sin(s.yaw_rad);
  const Eigen::Vector2d e_body(c * e_world.x() + sn * e_world.y(), -sn * e_world.x() + c * e_world.y());
  const Eigen::Vector2d v_body(c * s.v_world_mps.x() + sn * s.v_world_mps.y(),
                               -sn * s.v_world_mps.x() + c * s.v_world_mps.y());

  // Desired "acceleration" in (forward, left) command units, then map to roll/pitch signs:
  // forward needs pitch < 0 (nose down), left needs roll < 0 (bank left).
  Eigen::Vector2d a = gxy.kp * e_body - gxy.kd * v_body;
  const double i_cap = gxy.ki > 0 ? gxy.i_limit / gxy.ki : 0.0;
  Eigen::Vector2d a_total = a + gxy.ki * i_body_;
  for (int k = 0; k < 2; ++k) {
    const bool saturated = std::abs(a_total[k]) >= P.max_rp;
    // Anti-windup: integrate only while not saturated or when the error unwinds the integral.
    if (std::abs(e_body[k]) > P.integral_zone_m) continue;
    if (!saturated || e_body[k] * i_body_[k] < 0) i_body_[k] = std::clamp(i_body_[k] + e_body[k] * dt, -i_cap, i_cap);
  }
  a_total = a + gxy.ki * i_body_;

  const double e_z = sp.p_world_m.z() - s.p_world_m.z();
  double gaz = gz.kp * e_z - gz.kd * s.v_world_mps.z() + gz.ki * i_z_;
  const double iz_cap = gz.ki > 0 ? gz.i_limit / gz.ki : 0.0;
  if (std::abs(e_z) <= P.integral_zone_m && (std::abs(gaz) < P.max_gaz || e_z * i_z_ < 0)) i_z_ = std::clamp(i_z_ + e_z * dt, -iz_cap, iz_cap);

  const double e_yaw_deg = rad2deg(wrap_angle(sp.yaw_rad - s.yaw_rad));
  const double yaw_cmd = P.yaw.kp * e_yaw_deg - P.yaw.kd * rad2deg(s.yaw_rate_radps);

  DroneCommand u;
  u.hover = false;
  u.pitch = std::clamp(-a_total.x(), -P.max_rp, P.max_rp);
  u.roll = std::clamp(-a_total.y(), -P.max_rp, P.max_rp);
  u.gaz = std::clamp(gaz, -P.max_gaz, P.max_gaz);
  u.yaw = std::clamp(-yaw_cmd, -P.max_yaw, P.max_yaw);  // u.yaw > 0 turns clockwise
  return u;
}

}  // namespace alight
