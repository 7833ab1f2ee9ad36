#include "alight/mission/mission.h"

#include <fmt/format.h>

#include <cmath>

namespace alight {

const char* to_string(MissionState s) {
  switch (s) {
    case MissionState::kTakeoff: return "takeoff";
    case MissionState::kSettle: return "settle";
    case MissionState::kScan: return "scan";
    case MissionState::kSearch: return "search";
    case MissionState::kConfirmFront: return "confirm_front";
    case MissionState::kTurnToPad: return "turn_to_pad";
    case MissionState::kInitMap: return "init_map";
    case MissionState::kApproach: return "approach";
    case MissionState::kSwitchToBottom: return "switch_to_bottom";
    case MissionState::kAcquireBottom: return "acquire_bottom";
    case MissionState::kCenter: return "center";
    case MissionState::kDescend: return "descend";
    case MissionState::kLand: return "land";
    case MissionState::kLanded: return "landed";
    case MissionState::kRecoverClimb: return "recover_climb";
    case MissionState::kRecoverSearch: return "recover_search";
    case MissionState::kAbort: return "abort";
    case MissionState::kAborted: return "aborted";
  }
  return "unknown";
}

std::string MissionParams::validate() const {
  if (!(settle_altitude_m > 0.2 && settle_altitude_m < 3.0)) return "settle altitude must be in (0.2, 3) m";
  if (!(approach_altitude_m > 0.3 && approach_altitude_m < 3.0)) return "approach altitude must be in (0.3, 3) m";
  if (confirm_sightings < 1) return "confirm_sightings must be at least 1";
  if (!(center_tolerance_m > 0 && land_tolerance_m > 0)) return "tolerances must be positive";
  if (!(approach_tolerance_m > 0 && approach_fallback_tolerance_m >= approach_tolerance_m))
    return "approach tolerances must be positive, the fallback's at least the tolerance";
  if (!(approach_fallback_s > 0)) return "approach_fallback_s must be positive";
  if (!(recover_altitude_m >= approach_altitude_m)) return "recover altitude must not be below the approach altitude";
  if (recover_search_rings < 1 || recover_search_rings > 4) return "recover_search_rings must be in [1, 4]";
  if (!(scan_forward_m >= 0 && scan_forward_m <= 5.0)) return "scan_forward_m must be in [0, 5] m";
  if (scan_forward_m > 0 && !(scan_forward_step_m >= 0.1)) return "scan_forward_step_m must be at least 0.1 m";
  if (!(map_init_sway_m >= 0 && map_init_sway_m <= 1.0)) return "map_init_sway_m must be in [0, 1] m";
  if (map_init_sway_m > 0 && !(map_init_speed_mps > 0.02 && map_init_speed_mps <= 0.5))
    return "map_init_speed_mps must be in (0.02, 0.5] m/s";
  if (!(scan_forward_altitude_m > 0.2 && scan_forward_altitude_m < 3.0)) return "scan_forward_altitude_m must be in (0.2, 3) m";
  return control.validate();
}

Mission::Mission(MissionParams params) : params_(std::move(params)), pid_(params_.control) {}

void Mission::go(MissionState to, TimeNs t, std::string reason) {
  MissionTransition tr{t, state_, to, std::move(reason)};
  state_ = to;
  entered_ns_ = t;
  condition_since_ns_ = -1;
  reset_smoothing_ = true;
  transitions_.push_back(tr);
  if (on_transition) on_transition(tr);
}

void Mission::abort(TimeNs t, std::string reason) {
  if (state_ == MissionState::kAbort || state_ == MissionState::kAborted) return;
  abort_reason_ = reason;
  go(MissionState::kAbort, t, std::move(reason));
}

namespace {
Eigen::Vector2d heading_vector(double yaw) { return {std::cos(yaw), std::sin(yaw)}; }
Eigen::Vector2d rotate(double yaw, const Eigen::Vector2d& v) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  return {c * v.x() - s * v.y(), s * v.x() + c * v.y()};
}
}  // namespace

Setpoint Mission::over_pad(const EkfEstimate& e, double z) const {
  const double bottom_x = params_.mount.front_x_m - params_.mount.camera_spacing_m;
  Setpoint sp = setpoint_;
  sp.p_world_m.head<2>() = e.pad_world_m.head<2>() - rotate(sp.yaw_rad, {bottom_x, 0.0});
  sp.p_world_m.z() = z;
  return sp;
}

void Mission::start_scan() {
  scan_stage_ = 0;
  scan_origin_ = setpoint_.p_world_m;
  scan_yaw_ = setpoint_.yaw_rad;
  scan_started_ = true;
}

double Mission::bottom_camera_error(const EkfEstimate& e) const {
  const double bottom_x = params_.mount.front_x_m - params_.mount.camera_spacing_m;
  const Eigen::Vector2d cam = e.p_world_m.head<2>() + rotate(e.attitude_rad.yaw, {bottom_x, 0.0});
  return (e.pad_world_m.head<2>() - cam).norm();
}

DroneCommand Mission::fly(const MissionInputs& in, double dt) {
  ControlState s;
  s.p_world_m = in.estimate.p_world_m;
  s.v_world_mps = in.estimate.v_world_mps;
  s.yaw_rad = in.estimate.attitude_rad.yaw;
  s.yaw_rate_radps = in.estimate.yaw_rate_radps;
  // Centring and descent hold the bottom camera over the pad to a few cm: the stiffer gains.
  const bool fine = state_ == MissionState::kCenter || state_ == MissionState::kDescend;
  return pid_.update(s, setpoint_, dt, fine);
}

void Mission::face_pad(const EkfEstimate& e) {
  const Eigen::Vector3d rel = e.pad_rel_world();
  if (rel.head<2>().norm() > 0.3) setpoint_.yaw_rad = std::atan2(rel.y(), rel.x());
}

void Mission::start_approach(const EkfEstimate& e, TimeNs t) {
  const Setpoint target = over_pad(e, params_.approach_altitude_m);
  setpoint_ = target;
  approach_near_since_ns_ = -1;
  bottom_saw_pad_ = false;
  go(MissionState::kApproach, t,
     fmt::format("facing the pad; flying {:.2f} m to the target, climbing to {:.1f} m",
                 (target.p_world_m - e.p_world_m).head<2>().norm(), params_.approach_altitude_m));
}

MissionOutput Mission::step(const MissionInputs& in, TimeNs t) {
  MissionOutput out;
  const double dt = last_step_ns_ < 0 ? 0.03 : std::clamp(ns_to_s(t - last_step_ns_), 1e-3, 0.2);
  last_step_ns_ = t;
  if (!started_) {
    started_ = true;
    entered_ns_ = t;
    setpoint_.p_world_m = in.estimate.p_world_m;
    setpoint_.yaw_rad = in.estimate.attitude_rad.yaw;
  }
  const EkfEstimate& e = in.estimate;
  const Eigen::Matrix3d R_wb = rotation_from_rpy(e.attitude_rad);
  const CameraMount front = ardrone_mount(CameraId::kFront, params_.mount);
  // A forward sighting's place in the world (m).
  auto world_of = [&](const PadSighting& s) -> Eigen::Vector3d {
    return e.p_world_m + R_wb * (front.T_body_cam * s.p_pad_in_cam);
  };
  auto at_false_target = [&](const PadSighting& s) {
    if (s.camera != CameraId::kFront || false_targets_.empty()) return false;
    const Eigen::Vector3d w = world_of(s);
    for (const auto& f : false_targets_)
      if ((w - f).head<2>().norm() < params_.false_target_radius_m) return true;
    return false;
  };
  int front_sightings = 0, bottom_sightings = 0;
  for (std::size_t i = 0; i < in.sightings.size(); ++i) {
    const PadSighting& s = in.sightings[i];
    if (at_false_target(s)) {
      out.ignored_sightings.push_back(i);
      continue;
    }
    if (s.camera == CameraId::kFront) ++front_sightings;
    if (s.camera == CameraId::kBottom) {
      ++bottom_sightings;
      last_bottom_sighting_ns_ = t;
      bottom_saw_pad_ = true;
    }
  }
  // Conditions that end any mission.
  if (state_ != MissionState::kAbort && state_ != MissionState::kAborted &&
      state_ != MissionState::kLanded) {
    if (in.link_lost) abort(t, "link to the drone lost");
    else if (transitions_.empty() ? false : ns_to_s(t - transitions_.front().t_ns) > params_.mission_timeout_s)
      abort(t, fmt::format("mission took longer than {:.0f} s", params_.mission_timeout_s));
    else if (in.flight_state == FlightState::kEmergency) abort(t, "the drone is in emergency");
    else if (in.flight_state == FlightState::kLanded && state_ != MissionState::kTakeoff &&
             state_ != MissionState::kLand)
      abort(t, "the drone landed by itself (watchdog or low battery)");
  }
  // Held for a while: true once `cond` has been true continuously for `seconds`.
  auto held = [&](bool cond, double seconds) {
    if (!cond) {
      condition_since_ns_ = -1;
      return false;
    }
    if (condition_since_ns_ < 0) condition_since_ns_ = t;
    return ns_to_s(t - condition_since_ns_) >= seconds;
  };
  const double speed = e.v_world_mps.head<2>().norm();
  // Low-pass the centring error and the speed (time constant 0.4 s): the estimate jitters with
  // the optical-flow noise over the plain pad, and "held for a while" should not reset on it.
  {
    const double a = reset_smoothing_ ? 1.0 : 1.0 - std::exp(-dt / 0.4);
    reset_smoothing_ = false;
    smoothed_error_m_ += a * ((e.pad_known ? bottom_camera_error(e) : 1.0) - smoothed_error_m_);
    smoothed_speed_mps_ += a * (speed - smoothed_speed_mps_);
  }
  const bool pad_trusted = e.pad_known && std::sqrt(e.pad_rel_cov.trace()) < params_.max_pad_sigma_m &&
                           e.pad_rel_world().head<2>().norm() < params_.max_pad_distance_m;

  switch (state_) {
    case MissionState::kTakeoff: {
      if (in.flight_state == FlightState::kLanded) out.takeoff = true;
      if (in.flight_state == FlightState::kHovering || in.flight_state == FlightState::kFlying) {
        setpoint_.p_world_m = {e.p_world_m.x(), e.p_world_m.y(), params_.settle_altitude_m};
        setpoint_.yaw_rad = e.attitude_rad.yaw;
        pid_.reset();
        go(MissionState::kSettle, t, fmt::format("airborne at {:.2f} m", e.p_world_m.z()));
      } else if (in_state_s(t) > 15.0) {
        abort(t, "take-off did not complete in 15 s");
      }
      return out;
    }
    case MissionState::kSettle: {
      setpoint_.p_world_m.z() = params_.settle_altitude_m;
      if (front_sightings > 0) {
        confirm_points_.clear();
        go(MissionState::kConfirmFront, t, "pad seen by the forward camera");
      } else if (in_state_s(t) > params_.settle_time_s + 1.0 &&
                 std::abs(e.p_world_m.z() - params_.settle_altitude_m) < 0.08) {
        start_scan();
        go(MissionState::kScan, t, "pad not in view: scanning (altitude, left and right, a step back, then forward)");
      }
      break;
    }
    case MissionState::kScan: {
      // The forward camera's vertical view is narrow and its horizontal one not wide: look for
      // the pad by moving the set-point through a fixed pattern (altitude sweep, a look to
      // either side, a short step back), at limited rates.
      struct ScanPose {
        double z, yaw_deg, back_m;
      };
      const double lo = params_.scan_min_altitude_m, hi = params_.scan_max_altitude_m;
      std::vector<ScanPose> pattern = {{lo, 0, 0},   {lo, 35, 0},  {lo, -35, 0}, {lo, 0, 0},  {hi, 0, 0},
                                       {hi, 35, 0},  {hi, -35, 0}, {hi, 0, 0},   {0.6, 0, 0.4}, {lo, 0, 0.4},
                                       {hi, 0, 0.4}};
      // The pad may be ahead but too far to see: creep forward, sweeping the altitude at each step.
      const double fz = params_.scan_forward_altitude_m;
      for (double f = params_.scan_forward_step_m; f <= params_.scan_forward_m + 1e-9; f += params_.scan_forward_step_m) {
        pattern.push_back({fz, 0, -f});
        pattern.push_back({std::max(lo, fz - 0.5), 0, -f});
      }
      const int kStages = static_cast<int>(pattern.size());
      if (front_sightings > 0 && !scan_ignore_sightings_) {
        setpoint_.p_world_m = e.p_world_m;  // stay where the pad is in view
        setpoint_.yaw_rad = e.attitude_rad.yaw;
        confirm_points_.clear();
        go(MissionState::kConfirmFront, t, fmt::format("pad seen at {:.2f} m altitude", e.p_world_m.z()));
        break;
      }
      if (scan_stage_ >= kStages) {
        if (params_.search) {
          setpoint_.p_world_m.z() = params_.settle_altitude_m;
          go(MissionState::kSearch, t, "pad not found by the scan: searching (turning in place)");
        } else {
          abort(t, fmt::format("pad not in view of the forward camera (scanned {:.1f}-{:.1f} m, +-35 deg, up to {:.1f} m "
                               "ahead; try --search)", lo, hi, params_.scan_forward_m));
        }
        break;
      }
      const ScanPose& target = pattern[scan_stage_];
      const Eigen::Vector2d back = scan_origin_.head<2>() - target.back_m * heading_vector(scan_yaw_);
      const double target_yaw = wrap_angle(scan_yaw_ + deg2rad(target.yaw_deg));
      // Move the set-point toward the stage's pose.
      const double z_step = params_.scan_speed_mps * dt, yaw_step = deg2rad(25.0) * dt, xy_step = 0.2 * dt;
      double& z = setpoint_.p_world_m.z();
      z += std::clamp(target.z - z, -z_step, z_step);
      setpoint_.yaw_rad = wrap_angle(setpoint_.yaw_rad + std::clamp(wrap_angle(target_yaw - setpoint_.yaw_rad), -yaw_step, yaw_step));
      Eigen::Vector2d xy = setpoint_.p_world_m.head<2>();
      const Eigen::Vector2d dxy = back - xy;
      if (dxy.norm() > xy_step) xy += dxy * (xy_step / dxy.norm());
      else xy = back;
      setpoint_.p_world_m.head<2>() = xy;
      const bool reached = std::abs(z - target.z) < 1e-6 && std::abs(wrap_angle(setpoint_.yaw_rad - target_yaw)) < 1e-3 &&
                           (xy - back).norm() < 1e-6 && std::abs(e.p_world_m.z() - target.z) < 0.06 &&
                           std::abs(wrap_angle(e.attitude_rad.yaw - target_yaw)) < deg2rad(4.0) &&
                           (e.p_world_m.head<2>() - back).norm() < 0.1;
      if (reached) {
        ++scan_stage_;
        scan_ignore_sightings_ = false;
      }
      break;
    }
    case MissionState::kSearch: {
      setpoint_.yaw_rad = wrap_angle(e.attitude_rad.yaw - deg2rad(100.0) * params_.search_yaw_rate * 0.2);
      // The forward camera's narrow vertical view: the first half of the search at the approach
      // altitude (pads 2.2-4 m away), the second at the settle altitude (0.9-2.5 m); a turn takes
      // about 15 s at the default rate.
      setpoint_.p_world_m.z() = in_state_s(t) < 0.5 * params_.search_timeout_s
                                    ? params_.approach_altitude_m
                                    : params_.settle_altitude_m;
      if (front_sightings > 0) {
        setpoint_.yaw_rad = e.attitude_rad.yaw;
        confirm_points_.clear();
        go(MissionState::kConfirmFront, t, "pad found while searching");
      } else if (in_state_s(t) > params_.search_timeout_s) {
        abort(t, fmt::format("pad not found after searching for {:.0f} s", params_.search_timeout_s));
      }
      break;
    }
    case MissionState::kConfirmFront: {
      for (const auto& s : in.sightings) {
        if (s.camera != CameraId::kFront || at_false_target(s)) continue;
        confirm_points_.push_back(world_of(s));
        confirmed_dt_m_ = s.travel_distance_m;
      }
      const std::size_t window = static_cast<std::size_t>(params_.confirm_sightings) + 4;
      while (confirm_points_.size() > window) confirm_points_.erase(confirm_points_.begin());
      if (static_cast<int>(confirm_points_.size()) >= params_.confirm_sightings) {
        // The largest group of sightings that agree: within confirm_spread of one of them
        // (robust to an occasional wrong pose among them).
        const auto spread_limit = [&](const Eigen::Vector3d& c) {
          return std::max(params_.confirm_spread_m, params_.confirm_spread_rel * (c - e.p_world_m).norm());
        };
        std::vector<Eigen::Vector3d> best;
        for (const auto& c : confirm_points_) {
          std::vector<Eigen::Vector3d> group;
          for (const auto& p : confirm_points_)
            if ((p - c).norm() <= spread_limit(c)) group.push_back(p);
          if (group.size() > best.size()) best = group;
        }
        Eigen::Vector3d mean = Eigen::Vector3d::Zero();
        for (const auto& p : best) mean += p;
        mean /= static_cast<double>(best.size());
        double spread = 0;
        for (const auto& p : best) spread = std::max(spread, (p - mean).norm());
        // ... and they must be most of the recent ones (two pads seen in turn are not one pad).
        const bool majority = 10 * best.size() >= 7 * confirm_points_.size();
        const bool agree = static_cast<int>(best.size()) >= params_.confirm_sightings && majority;
        // The filter's pad may come from other sightings than these: a false detection during the
        // scan initialised it elsewhere, and the gate has rejected the true pad ever since (seen at
        // 4 m in the hall). The agreeing sightings start it again; the turn waits until it is
        // trusted.
        const bool filter_elsewhere =
            e.pad_known && (e.pad_world_m - mean).norm() > spread_limit(mean);
        if (agree && filter_elsewhere)
          out.reset_pad_landmark = true;
        else if (agree && pad_trusted) {
          const Eigen::Vector3d rel = e.pad_rel_world();
          setpoint_.yaw_rad = std::atan2(rel.y(), rel.x());
          go(MissionState::kTurnToPad, t,
             fmt::format("{} of {} sightings agree (spread {:.3f} m), d_t = {:.2f} m, bearing {:.1f} deg",
                         best.size(), confirm_points_.size(), spread, confirmed_dt_m_,
                         rad2deg(wrap_angle(setpoint_.yaw_rad - e.attitude_rad.yaw))));
        }
      }
      if (state_ == MissionState::kConfirmFront && in_state_s(t) > params_.confirm_timeout_s) {
        if (confirm_retries_ < params_.confirm_retries) {
          // Too few or scattered sightings (a far, tiny pad): scan on from the next stage, which
          // brings the drone closer.
          ++confirm_retries_;
          if (!scan_started_) start_scan();
          scan_ignore_sightings_ = true;
          go(MissionState::kScan, t, fmt::format("{} sightings, not consistent: scanning on (retry {} of {})",
                                                 confirm_points_.size(), confirm_retries_, params_.confirm_retries));
        } else if (params_.search) go(MissionState::kSearch, t, "sightings not consistent: searching again");
        else abort(t, "the forward sightings of the pad were not consistent");
      }
      break;
    }
    case MissionState::kTurnToPad: {
      face_pad(e);
      const double err = std::abs(rad2deg(wrap_angle(setpoint_.yaw_rad - e.attitude_rad.yaw)));
      if (held(err < params_.face_tolerance_deg, 0.4)) {
        if (in.slam_map_needed && params_.map_init_sway_m > 0) {
          map_init_origin_ = setpoint_.p_world_m = e.p_world_m;
          map_init_left_ = heading_vector(setpoint_.yaw_rad + 0.5 * kPi);
          map_init_out_m_ = 0.0;
          map_init_returning_ = false;
          go(MissionState::kInitMap, t,
             fmt::format("facing the pad; the SLAM has no map: swaying {:.2f} m sideways and back first",
                         params_.map_init_sway_m));
        } else {
          start_approach(e, t);
        }
      } else if (in_state_s(t) > 8.0) {
        abort(t, "could not turn to face the pad");
      }
      break;
    }
    case MissionState::kInitMap: {
      // Out to the left of the pad's bearing and back, facing the pad; the set-point moves at
      // map_init_speed and the drone must reach each end before the next leg.
      face_pad(e);
      const double target = map_init_returning_ ? 0.0 : params_.map_init_sway_m;
      const double step = params_.map_init_speed_mps * dt;
      map_init_out_m_ += std::clamp(target - map_init_out_m_, -step, step);
      setpoint_.p_world_m = map_init_origin_;
      setpoint_.p_world_m.head<2>() += map_init_out_m_ * map_init_left_;
      // (The position controller lags a moving set-point by ~0.1 m: a leg ends near its end, and
      // the approach takes over from wherever the return leg ends.)
      const bool at_end = std::abs(map_init_out_m_ - target) < 1e-9 &&
                          (e.p_world_m.head<2>() - setpoint_.p_world_m.head<2>()).norm() < (map_init_returning_ ? 0.15 : 0.1);
      if (!pad_trusted) {
        abort(t, "the pad's estimated position is not trustworthy");
      } else if (at_end && map_init_returning_) {
        start_approach(e, t);
      } else if (at_end) {
        map_init_returning_ = true;
      } else if (in_state_s(t) > params_.map_init_timeout_s) {
        start_approach(e, t);  // the sway is an aid, not a condition: fly on without it
      }
      break;
    }
    case MissionState::kApproach: {
      setpoint_ = over_pad(e, params_.approach_altitude_m);
      const double err = (setpoint_.p_world_m - e.p_world_m).head<2>().norm();
      const bool at_altitude = std::abs(e.p_world_m.z() - params_.approach_altitude_m) < 0.1;
      const bool near = err < params_.approach_fallback_tolerance_m && at_altitude;
      if (near && approach_near_since_ns_ < 0) approach_near_since_ns_ = t;
      const bool near_long =
          near && ns_to_s(t - approach_near_since_ns_) >= params_.approach_fallback_s;
      if (!pad_trusted) {
        abort(t, "the pad's estimated position is not trustworthy");
      } else if (held(err < params_.approach_tolerance_m &&
                          speed < params_.approach_speed_tolerance_mps && at_altitude,
                      0.2) ||
                 near_long) {
        approach_end_ns_ = t;
        go(MissionState::kSwitchToBottom, t,
           fmt::format("at the target (error {:.3f} m{})", err,
                       near_long ? ", after settling" : ""));
      } else if (in_state_s(t) > 25.0) {
        abort(t, "did not reach the target point in 25 s");
      }
      break;
    }
    case MissionState::kSwitchToBottom: {
      out.select_camera = CameraId::kBottom;
      if (in.streaming_camera == CameraId::kBottom && in.last_frame_capture_ns > entered_ns_)
        go(MissionState::kAcquireBottom, t, "bottom camera streaming");
      else if (in_state_s(t) > params_.camera_switch_timeout_s)
        abort(t, "the bottom camera's stream did not start");
      break;
    }
    case MissionState::kAcquireBottom: {
      if (bottom_sightings > 0) {
        out.reset_pad_landmark = true;
        go(MissionState::kCenter, t, "pad seen by the bottom camera");
      } else if (in_state_s(t) > params_.acquire_timeout_s) {
        go(MissionState::kRecoverClimb, t, "pad not below: climbing to widen the view");
      }
      break;
    }
    case MissionState::kCenter: {
      setpoint_ = over_pad(e, params_.approach_altitude_m);
      const double err = smoothed_error_m_;
      if (ns_to_s(t - last_bottom_sighting_ns_) > params_.lost_timeout_s) {
        go(MissionState::kRecoverClimb, t, "pad lost while centring");
      } else if (held(err < params_.center_tolerance_m && smoothed_speed_mps_ < 0.1, params_.center_hold_s)) {
        go(MissionState::kDescend, t, fmt::format("centred (error {:.3f} m)", err));
      } else if (in_state_s(t) > 25.0) {
        abort(t, "could not centre over the pad in 25 s");
      }
      break;
    }
    case MissionState::kDescend: {
      const double z_target = e.pad_world_m.z() + params_.descend_height_above_pad_m;
      setpoint_ = over_pad(e, z_target);
      const double err = smoothed_error_m_;
      if (ns_to_s(t - last_bottom_sighting_ns_) > params_.lost_timeout_s) {
        go(MissionState::kRecoverClimb, t, "pad lost while descending");
      } else if (held(err < params_.land_tolerance_m && smoothed_speed_mps_ < 0.08 &&
                          std::abs(e.p_world_m.z() - z_target) < 0.06,
                      params_.land_hold_s)) {
        go(MissionState::kLand, t, fmt::format("over the pad (error {:.3f} m): landing", err));
      } else if (in_state_s(t) > 20.0) {
        go(MissionState::kLand, t, fmt::format("descent not settled in 20 s (error {:.3f} m): landing", err));
      }
      break;
    }
    case MissionState::kLand: {
      out.land = true;
      if (in.flight_state == FlightState::kLanded) go(MissionState::kLanded, t, "on the ground");
      return out;
    }
    case MissionState::kLanded: {
      out.done = true;
      return out;
    }
    case MissionState::kRecoverClimb: {
      if (e.pad_known) setpoint_ = over_pad(e, params_.recover_altitude_m);
      else setpoint_.p_world_m.z() = params_.recover_altitude_m;
      if (bottom_sightings > 0) {
        out.reset_pad_landmark = true;
        go(MissionState::kCenter, t, "pad found again after climbing");
      } else if (held(std::abs(e.p_world_m.z() - params_.recover_altitude_m) < 0.08, 1.0) ||
                 in_state_s(t) > 8.0) {
        recover_center_ = setpoint_.p_world_m;
        recover_leg_ = 0;
        go(MissionState::kRecoverSearch, t, "pad still not seen: searching around the estimate");
      }
      break;
    }
    case MissionState::kRecoverSearch: {
      const int leg = static_cast<int>(in_state_s(t) / params_.recover_search_leg_s);
      if (bottom_sightings > 0) {
        out.reset_pad_landmark = true;
        go(MissionState::kCenter, t, "pad found while searching");
      } else if (leg >= 4 * params_.recover_search_rings && !bottom_saw_pad_ &&
                 static_cast<int>(false_targets_.size()) < params_.false_target_retries) {
        false_targets_.push_back(e.pad_world_m);
        out.reset_pad_landmark = true;
        out.select_camera = CameraId::kFront;
        setpoint_.p_world_m = e.p_world_m;
        confirm_points_.clear();
        go(MissionState::kSearch, t,
           fmt::format("no pad below the target: the forward camera saw something else; turning in "
                       "place to look again, high then low (ignoring sightings within {:.1f} m of "
                       "that place)",
                       params_.false_target_radius_m));
      } else if (leg >= 4 * params_.recover_search_rings) {
        abort(t, "pad lost and not found again");
      } else {
        const int ring = leg / 4;
        const double angle = setpoint_.yaw_rad + leg * kPi / 2.0 + ring * kPi / 4.0;
        setpoint_.p_world_m = recover_center_;
        setpoint_.p_world_m.head<2>() += (ring + 1) * params_.recover_search_radius_m * heading_vector(angle);
      }
      break;
    }
    case MissionState::kAbort: {
      // Safe: hover and land in place.
      out.land = true;
      if (in.flight_state == FlightState::kLanded) go(MissionState::kAborted, t, "landed in place");
      // A silent drone never reports landing; its own watchdog lands it (2 s without commands).
      else if (in.link_lost && in_state_s(t) > 5.0) go(MissionState::kAborted, t, "link lost: the drone lands by itself");
      return out;
    }
    case MissionState::kAborted: {
      out.done = true;
      return out;
    }
  }
  if (state_ == MissionState::kAbort) {
    out.land = true;
    return out;
  }
  out.command = fly(in, dt);
  return out;
}

}  // namespace alight
