#include "alight/slam/navdata_odometry.h"

#include <algorithm>
#include <cmath>

namespace alight::slam {

std::string NavdataOdometryParams::validate() const {
  if (!(sonar_jump_m > 0)) return "odometry: sonar_jump_m must be positive";
  if (!(history_s > 0)) return "odometry: history_s must be positive";
  return {};
}

Eigen::Isometry3d OdometrySample::T_odom_body() const {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = rotation_from_rpy(attitude_rad);
  T.translation() = p_odom_m;
  return T;
}

NavdataOdometry::NavdataOdometry(NavdataOdometryParams params) : params_(params) {}

void NavdataOdometry::reset() { *this = NavdataOdometry(params_); }

void NavdataOdometry::add(const NavdataMessage& m) {
  if (!started_) {
    started_ = true;
    yaw0_rad_ = m.attitude_rad.yaw;
    latest_ = OdometrySample{};
    latest_.t_ns = m.t_capture_ns;
    latest_.attitude_rad = {m.attitude_rad.roll, m.attitude_rad.pitch, 0.0};
    latest_.p_odom_m.z() = m.flight_state == FlightState::kLanded ? 0.0 : m.altitude_m;
    z_at_last_sonar_m_ = latest_.p_odom_m.z();
    history_.push_back(latest_);
    return;
  }
  if (m.t_capture_ns <= latest_.t_ns) return;
  const double dt = ns_to_s(m.t_capture_ns - latest_.t_ns);
  OdometrySample s = latest_;
  s.t_ns = m.t_capture_ns;
  s.attitude_rad = {m.attitude_rad.roll, m.attitude_rad.pitch, wrap_angle(m.attitude_rad.yaw - yaw0_rad_)};
  // Body velocities (optical flow, FLU) into odom with the attitude.
  const Eigen::Vector3d v_odom = rotation_from_rpy(s.attitude_rad) * m.velocity_body_mps;
  s.p_odom_m += v_odom * dt;
  if (m.flight_state == FlightState::kLanded) s.p_odom_m.z() = latest_.p_odom_m.z();
  if (m.sonar_altitude_m && *m.sonar_altitude_m >= params_.sonar_min_valid_m) {
    const double range = *m.sonar_altitude_m;
    if (last_sonar_m_) {
      // A step of the range that the vertical velocity does not explain: the ground below
      // changed height (the box under the pad). Keep the height continuous.
      const double expected = s.p_odom_m.z() - z_at_last_sonar_m_;
      const double step = (range - *last_sonar_m_) - expected;
      if (std::abs(step) > params_.sonar_jump_m) {
        ground_offset_m_ -= step;
        ++s.ground_jumps;
      }
    } else {
      // First real range (after the sonar's floor at take-off): the ground is the start floor.
      ground_offset_m_ = 0.0;
    }
    last_sonar_m_ = range;
    s.p_odom_m.z() = range + ground_offset_m_;
    z_at_last_sonar_m_ = s.p_odom_m.z();
    s.sonar_valid = true;
    heights_.push_back({s.t_ns, s.p_odom_m.z(), s.ground_jumps, true});
  } else if (m.sonar_altitude_m) {
    last_sonar_m_.reset();  // at the sonar's floor: no range
    s.sonar_valid = false;
    heights_.push_back({s.t_ns, 0.0, s.ground_jumps, false});
  }
  latest_ = s;
  history_.push_back(s);
  while (history_.size() > 2 && ns_to_s(s.t_ns - history_.front().t_ns) > params_.history_s) history_.pop_front();
  while (heights_.size() > 2 && ns_to_s(s.t_ns - heights_.front().t_ns) > params_.history_s) heights_.pop_front();
}

std::optional<double> NavdataOdometry::smoothed_height(TimeNs t_ns, double half_window_s) const {
  const TimeNs hw = s_to_ns(half_window_s);
  int before = 0, after = 0, jumps = -1;
  double st = 0, sz = 0, stt = 0, stz = 0, n = 0;
  for (const auto& h : heights_) {
    if (h.t_ns < t_ns - hw || h.t_ns > t_ns + hw) continue;
    if (!h.valid) return std::nullopt;
    if (jumps < 0) jumps = h.ground_jumps;
    if (h.ground_jumps != jumps) return std::nullopt;  // the ground changed in the window
    (h.t_ns <= t_ns ? before : after) += 1;
    const double dt = ns_to_s(h.t_ns - t_ns);
    st += dt;
    sz += h.z_m;
    stt += dt * dt;
    stz += dt * h.z_m;
    n += 1;
  }
  if (before < 2 || after < 2) return std::nullopt;
  // Least-squares line z = a + b dt; the height at t is a.
  const double det = n * stt - st * st;
  if (std::abs(det) < 1e-12) return sz / n;
  return (stt * sz - st * stz) / det;
}

std::optional<EulerRpy> NavdataOdometry::smoothed_attitude(TimeNs t_ns, double half_window_s) const {
  const auto centre = at(t_ns);
  if (!centre) return std::nullopt;
  const TimeNs hw = s_to_ns(half_window_s);
  double roll = 0, pitch = 0, dyaw = 0;
  int n = 0, before = 0, after = 0;
  for (const auto& s : history_) {
    if (s.t_ns < t_ns - hw || s.t_ns > t_ns + hw) continue;
    roll += s.attitude_rad.roll;
    pitch += s.attitude_rad.pitch;
    dyaw += wrap_angle(s.attitude_rad.yaw - centre->attitude_rad.yaw);
    ++n;
    before += s.t_ns < t_ns ? 1 : 0;
    after += s.t_ns > t_ns ? 1 : 0;
  }
  if (before == 0 || after == 0) return centre->attitude_rad;
  return EulerRpy{roll / n, pitch / n, wrap_angle(centre->attitude_rad.yaw + dyaw / n)};
}

std::optional<OdometrySample> NavdataOdometry::at(TimeNs t_ns) const {
  if (!started_ || history_.empty()) return std::nullopt;
  if (t_ns <= history_.front().t_ns) return history_.front();
  if (t_ns >= history_.back().t_ns) return history_.back();
  auto it = std::lower_bound(history_.begin(), history_.end(), t_ns,
                             [](const OdometrySample& s, TimeNs t) { return s.t_ns < t; });
  const OdometrySample& b = *it;
  const OdometrySample& a = *(it - 1);
  const double f = static_cast<double>(t_ns - a.t_ns) / static_cast<double>(std::max<TimeNs>(1, b.t_ns - a.t_ns));
  OdometrySample s = f < 0.5 ? a : b;
  s.t_ns = t_ns;
  s.p_odom_m = a.p_odom_m + f * (b.p_odom_m - a.p_odom_m);
  s.attitude_rad.roll = a.attitude_rad.roll + f * (b.attitude_rad.roll - a.attitude_rad.roll);
  s.attitude_rad.pitch = a.attitude_rad.pitch + f * (b.attitude_rad.pitch - a.attitude_rad.pitch);
  s.attitude_rad.yaw = wrap_angle(a.attitude_rad.yaw + f * wrap_angle(b.attitude_rad.yaw - a.attitude_rad.yaw));
  return s;
}

}  // namespace alight::slam
