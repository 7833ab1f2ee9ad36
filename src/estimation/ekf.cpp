#include "alight/estimation/ekf.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>

namespace alight {

using namespace ekf_index;

std::string EkfParams::validate() const {
  if (!(max_step_ms > 0 && max_step_ms <= 20)) return "max_step_ms must be in (0, 20]";
  if (control_delay_ms < 0 || commit_horizon_ms < 50) return "bad control delay or commit horizon";
  if (!(velocity_meas_mps > 0 && sonar_meas_m > 0 && attitude_meas_rad > 0 && yaw_meas_rad > 0))
    return "measurement noise must be positive";
  return {};
}

Ekf::Ekf(EkfParams params) : params_(params) {}

void Ekf::initialize(const NavdataMessage& first) {
  base_ = Filter{};
  base_.t_ns = first.t_capture_ns;
  yaw_offset_rad_ = first.attitude_rad.yaw;
  base_.x.setZero();
  base_.x[kPos + 2] = first.flight_state == FlightState::kLanded ? 0.0 : first.altitude_m;
  base_.x[kRoll] = first.attitude_rad.roll;
  base_.x[kPitch] = first.attitude_rad.pitch;
  base_.P.setZero();
  base_.P.diagonal().segment<3>(kPos) << 1e-6, 1e-6, 0.05 * 0.05;
  base_.P.diagonal().segment<3>(kVel).setConstant(0.1 * 0.1);
  base_.P.diagonal().segment<3>(kRoll).setConstant(1e-4);
  base_.P(kYaw, kYaw) = 1e-6;
  base_.P(kYawRate, kYawRate) = 0.01;
  base_.P.diagonal().segment<3>(kPad).setConstant(1e4);
  base_.P.diagonal().segment<2>(kFlowBias).setConstant(params_.flow_bias_initial_mps * params_.flow_bias_initial_mps);
  base_.P.diagonal().segment<3>(kClone).setConstant(1e-6);  // set by the first visual displacement
  base_.P(kVisualScale, kVisualScale) = params_.visual_scale_initial * params_.visual_scale_initial;
  pending_.clear();
  commands_.clear();
  initialized_ = true;
}

void Ekf::add_command(TimeNs t_sent_ns, const DroneCommand& u) {
  const TimeNs t_eff = t_sent_ns + ms_to_ns(params_.control_delay_ms);
  while (!commands_.empty() && commands_.back().t_effective_ns > t_eff) commands_.pop_back();
  commands_.push_back({t_eff, u.clamped()});
}

const DroneCommand& Ekf::command_at(TimeNs t_ns) const {
  static const DroneCommand kHover = DroneCommand::hover_in_place();
  for (auto it = commands_.rbegin(); it != commands_.rend(); ++it)
    if (it->t_effective_ns <= t_ns) return it->u;
  return kHover;
}

namespace {
template <typename M>
void insert_sorted(std::deque<M>& q, M m) {
  auto it = std::upper_bound(q.begin(), q.end(), m.t_ns,
                             [](TimeNs t, const M& e) { return t < e.t_ns; });
  q.insert(it, std::move(m));
}
}  // namespace

void Ekf::add_navdata(const NavdataMessage& m) {
  if (!initialized_) {
    initialize(m);
    return;
  }
  const TimeNs t = params_.compensate_delays ? m.t_capture_ns : m.t_arrival_ns;
  if (t < base_.t_ns) {
    ++stats_.too_old;
    return;
  }
  Measurement meas{Measurement::Kind::kNavdata, t, m, {}, Eigen::Vector3d::Zero(), 0.0};
  insert_sorted(pending_, std::move(meas));
}

void Ekf::add_pad_observation(TimeNs t_capture_ns, TimeNs t_arrival_ns, const CameraMount& mount,
                              const Eigen::Vector3d& p_pad_in_cam) {
  const TimeNs t = params_.compensate_delays ? t_capture_ns : t_arrival_ns;
  if (!initialized_ || t < base_.t_ns) {
    ++stats_.too_old;
    return;
  }
  insert_sorted(pending_, Measurement{Measurement::Kind::kPad, t, {}, mount, p_pad_in_cam, 0.0});
}

void Ekf::add_visual_position(TimeNs t, const Eigen::Vector3d& p, double std_m) {
  if (!initialized_ || t < base_.t_ns) {
    ++stats_.too_old;
    return;
  }
  insert_sorted(pending_, Measurement{Measurement::Kind::kVisual, t, {}, CameraMount{}, p, std_m});
}

void Ekf::add_visual_displacement(TimeNs t, TimeNs t_from, const Eigen::Vector3d& d, double std_m,
                                  double new_scale_std) {
  if (!initialized_ || t < base_.t_ns) {
    ++stats_.too_old;
    return;
  }
  Measurement m{Measurement::Kind::kVisualDisplacement, t, {}, {}, d, std_m};
  m.t_from_ns = t_from < t ? t_from : -1;
  m.new_scale_std = new_scale_std;
  insert_sorted(pending_, std::move(m));
}

void Ekf::reset_pad() {
  base_.pad_initialized = false;
  base_.P.block<3, kSize>(kPad, 0).setZero();
  base_.P.block<kSize, 3>(0, kPad).setZero();
  base_.P.block<3, 3>(kPad, kPad) = Eigen::Matrix3d::Identity() * 1e4;
}

EkfVector Ekf::derivative(const EkfVector& x, const DroneCommand& u) const {
  const auto& m = params_.model;
  const double roll = x[kRoll], pitch = x[kPitch], yaw = x[kYaw];
  const double cy = std::cos(yaw), sy = std::sin(yaw);
  double roll_ref, pitch_ref, yr_ref, vz_ref;
  if (u.hover) {
    const double v_fwd = cy * x[kVel] + sy * x[kVel + 1];
    const double v_left = -sy * x[kVel] + cy * x[kVel + 1];
    pitch_ref = std::clamp(-m.hover_velocity_gain * v_fwd, -m.max_tilt_rad, m.max_tilt_rad);
    roll_ref = std::clamp(m.hover_velocity_gain * v_left, -m.max_tilt_rad, m.max_tilt_rad);
    yr_ref = 0.0;
    vz_ref = 0.0;
  } else {
    roll_ref = u.roll * m.max_tilt_rad;
    pitch_ref = -u.pitch * m.max_tilt_rad;
    yr_ref = -u.yaw * m.max_yaw_rate_radps;
    vz_ref = u.gaz * m.max_vz_mps;
  }
  // Horizontal part of the thrust axis R_world_body * e_z.
  const double sr = std::sin(roll), cr = std::cos(roll), sp = std::sin(pitch);
  const double fx = cy * sp * cr + sy * sr;
  const double fy = sy * sp * cr - cy * sr;
  EkfVector d = EkfVector::Zero();
  d.segment<3>(kPos) = x.segment<3>(kVel);
  d[kVel] = m.drag_per_s * (m.thrust_speed_mps * fx - x[kVel]);
  d[kVel + 1] = m.drag_per_s * (m.thrust_speed_mps * fy - x[kVel + 1]);
  d[kVel + 2] = m.vz_rate_per_s * (vz_ref - x[kVel + 2]);
  d[kRoll] = m.attitude_rate_per_s * (roll_ref - roll);
  d[kPitch] = m.attitude_rate_per_s * (pitch_ref - pitch);
  d[kYaw] = x[kYawRate];
  d[kYawRate] = m.yaw_rate_rate_per_s * (yr_ref - x[kYawRate]);
  return d;
}

void Ekf::predict(Filter& f, TimeNs t_ns) const {
  const TimeNs max_step = ms_to_ns(params_.max_step_ms);
  while (f.t_ns < t_ns) {
    const TimeNs step = std::min(max_step, t_ns - f.t_ns);
    const double dt = ns_to_s(step);
    const DroneCommand& u = command_at(f.t_ns);
    const EkfVector d0 = derivative(f.x, u);
    // Numeric Jacobian of the derivative (forward differences), F = I + J dt. Only the motion
    // states (the first kPad) move and depend on each other: F = [A 0; 0 I], A = F(0:kPad, 0:kPad).
    constexpr int kM = kPad;
    Eigen::Matrix<double, kM, kM> A = Eigen::Matrix<double, kM, kM>::Identity();
    for (int i = 0; i < kM; ++i) {
      EkfVector xp = f.x;
      const double h = 1e-6;
      xp[i] += h;
      A.col(i) += (derivative(xp, u) - d0).head<kM>() * (dt / h);
    }
    f.x += d0 * dt;
    f.x[kYaw] = wrap_angle(f.x[kYaw]);
    EkfMatrix Q = EkfMatrix::Zero();
    const double a2 = params_.accel_noise_mps2 * params_.accel_noise_mps2;
    Q(kVel, kVel) = Q(kVel + 1, kVel + 1) = a2;
    Q(kVel + 2, kVel + 2) = params_.vz_accel_noise_mps2 * params_.vz_accel_noise_mps2;
    Q(kRoll, kRoll) = Q(kPitch, kPitch) = Q(kYaw, kYaw) =
        params_.attitude_noise_rad * params_.attitude_noise_rad;
    Q(kYawRate, kYawRate) = params_.yaw_rate_noise_radps2 * params_.yaw_rate_noise_radps2;
    Q.diagonal().segment<3>(kPad).setConstant(params_.pad_drift_m * params_.pad_drift_m);
    Q.diagonal().segment<2>(kFlowBias).setConstant(params_.flow_bias_walk_mps * params_.flow_bias_walk_mps);
    Q(kVisualScale, kVisualScale) = params_.visual_scale_walk * params_.visual_scale_walk;
    // P <- F P F^T + Q dt, blockwise: [A P11 A^T, A P12; P21 A^T, P22].
    constexpr int kR = kSize - kM;
    const Eigen::Matrix<double, kM, kM> P11 = A * f.P.topLeftCorner<kM, kM>() * A.transpose();
    const Eigen::Matrix<double, kM, kR> P12 = A * f.P.topRightCorner<kM, kR>();
    f.P.topLeftCorner<kM, kM>() = P11;
    f.P.topRightCorner<kM, kR>() = P12;
    f.P.bottomLeftCorner<kR, kM>() = P12.transpose();
    f.P += Q * dt;
    f.P = 0.5 * (f.P + f.P.transpose()).eval();
    f.t_ns += step;
  }
}

template <int M>
bool Ekf::update(Filter& f, const Eigen::Matrix<double, M, 1>& nu,
                 const Eigen::Matrix<double, M, kSize>& H, const Eigen::Matrix<double, M, M>& R,
                 double gate, EkfStats& st) const {
  const Eigen::Matrix<double, M, M> S = H * f.P * H.transpose() + R;
  const Eigen::Matrix<double, M, M> S_inv = S.inverse();
  const double d2 = nu.dot(S_inv * nu);
  if (!std::isfinite(d2) || d2 > gate) {
    ++st.gated;
    return false;
  }
  const Eigen::Matrix<double, kSize, M> K = f.P * H.transpose() * S_inv;
  f.x += K * nu;
  f.x[kYaw] = wrap_angle(f.x[kYaw]);
  // Joseph form keeps P symmetric positive definite.
  const EkfMatrix IKH = EkfMatrix::Identity() - K * H;
  f.P = IKH * f.P * IKH.transpose() + K * R * K.transpose();
  // Rounding leaves P slightly asymmetric, and the asymmetry grew through the pad updates until
  // P lost its positive definiteness (seen as a negative pad-relative variance, the mission
  // aborting on an "untrustworthy" pad): keep it exactly symmetric.
  f.P = 0.5 * (f.P + f.P.transpose()).eval();
  return true;
}

void Ekf::fuse_navdata(Filter& f, const NavdataMessage& m, EkfStats& st) const {
  // Roll and pitch (the drone's own estimate, accurate).
  {
    Eigen::Matrix<double, 2, 1> nu(m.attitude_rad.roll - f.x[kRoll], m.attitude_rad.pitch - f.x[kPitch]);
    Eigen::Matrix<double, 2, kSize> H = Eigen::Matrix<double, 2, kSize>::Zero();
    H(0, kRoll) = H(1, kPitch) = 1.0;
    const double s2 = params_.attitude_meas_rad * params_.attitude_meas_rad;
    update<2>(f, nu, H, Eigen::Matrix2d::Identity() * s2, 1e9, st);
  }
  // Yaw relative to the odom frame.
  {
    Eigen::Matrix<double, 1, 1> nu;
    nu << wrap_angle(m.attitude_rad.yaw - yaw_offset_rad_ - f.x[kYaw]);
    Eigen::Matrix<double, 1, kSize> H = Eigen::Matrix<double, 1, kSize>::Zero();
    H(0, kYaw) = 1.0;
    Eigen::Matrix<double, 1, 1> R;
    R << params_.yaw_meas_rad * params_.yaw_meas_rad;
    update<1>(f, nu, H, R, 1e9, st);
  }
  // Body-frame horizontal velocities from the optical flow, biased: h = R(yaw)^T v + b.
  {
    const double c = std::cos(f.x[kYaw]), s = std::sin(f.x[kYaw]);
    const double vx = f.x[kVel], vy = f.x[kVel + 1];
    Eigen::Matrix<double, 2, 1> h(c * vx + s * vy + f.x[kFlowBias], -s * vx + c * vy + f.x[kFlowBias + 1]);
    Eigen::Matrix<double, 2, 1> nu(m.velocity_body_mps.x() - h[0], m.velocity_body_mps.y() - h[1]);
    Eigen::Matrix<double, 2, kSize> H = Eigen::Matrix<double, 2, kSize>::Zero();
    H(0, kVel) = c;
    H(0, kVel + 1) = s;
    H(0, kYaw) = -s * vx + c * vy;
    H(1, kVel) = -s;
    H(1, kVel + 1) = c;
    H(1, kYaw) = -c * vx - s * vy;
    H(0, kFlowBias) = H(1, kFlowBias + 1) = 1.0;
    // Adaptive noise: the optical flow is much worse over plain ground (the pad's white
    // square) than the nominal std says; follow the innovations' recent power (time constant
    // ~0.5 s at 200 Hz), never below the nominal value.
    const double a = 0.01;
    f.velocity_innovation_power = (1 - a) * f.velocity_innovation_power + a * 0.5 * nu.squaredNorm();
    const double s2 = std::max(params_.velocity_meas_mps * params_.velocity_meas_mps,
                               std::min(0.5 * 0.5, f.velocity_innovation_power));
    update<2>(f, nu, H, Eigen::Matrix2d::Identity() * s2, params_.gate_chi2_2dof * 4, st);
  }
  ++st.navdata_fused;
  // Sonar: range to what is below, along the tilted body axis.
  if (m.sonar_altitude_m && m.flight_state != FlightState::kLanded) {
    const double tilt_cos = std::max(0.5, std::cos(f.x[kRoll]) * std::cos(f.x[kPitch]));
    const double predicted = (f.x[kPos + 2] - f.ground_offset_m) / tilt_cos;
    const double nu0 = *m.sonar_altitude_m - predicted;
    // While taking off the drone climbs on its own (the model does not know how fast): follow
    // the sonar closely and do not mistake the climb for a step of the ground.
    const bool taking_off = m.flight_state == FlightState::kTakingOff;
    // A step of the range with no matching motion: the ground below changed (the pad's box).
    if (!taking_off && std::abs(nu0) > params_.sonar_jump_m) {
      f.sonar_jump_sum += nu0;
      if (++f.sonar_jump_votes >= 2) {
        f.ground_offset_m -= f.sonar_jump_sum / f.sonar_jump_votes * tilt_cos;
        f.sonar_jump_votes = 0;
        f.sonar_jump_sum = 0.0;
        ++st.ground_jumps;
      }
      return;
    }
    f.sonar_jump_votes = 0;
    f.sonar_jump_sum = 0.0;
    Eigen::Matrix<double, 1, 1> nu;
    nu << nu0;
    Eigen::Matrix<double, 1, kSize> H = Eigen::Matrix<double, 1, kSize>::Zero();
    H(0, kPos + 2) = 1.0 / tilt_cos;
    Eigen::Matrix<double, 1, 1> R;
    R << params_.sonar_meas_m * params_.sonar_meas_m;
    if (taking_off) {
      f.P(kPos + 2, kPos + 2) += 0.05 * 0.05;
      f.P(kVel + 2, kVel + 2) += 0.2 * 0.2;
    }
    if (update<1>(f, nu, H, R, taking_off ? 1e9 : params_.gate_chi2_1dof, st)) ++st.sonar_fused;
  }
}

namespace {
// p_pad_in_cam predicted from the state.
Eigen::Vector3d predict_pad_in_cam(const EkfVector& x, const CameraMount& mount) {
  const Eigen::Matrix3d R_wb = rotation_from_rpy({x[kRoll], x[kPitch], x[kYaw]});
  const Eigen::Vector3d p_body = R_wb.transpose() * (x.segment<3>(kPad) - x.segment<3>(kPos));
  return mount.T_body_cam.inverse() * p_body;
}
}  // namespace

void Ekf::fuse_pad(Filter& f, const Measurement& m, EkfStats& st) const {
  const double dist = m.p.norm();
  const double s_lat = params_.pad_meas_base_m + params_.pad_meas_rel * dist;
  const double s_dep = s_lat * params_.pad_depth_factor;
  const Eigen::Vector3d u = m.p / std::max(dist, 1e-6);
  Eigen::Matrix3d R_cam = s_lat * s_lat * Eigen::Matrix3d::Identity() +
                          (s_dep * s_dep - s_lat * s_lat) * u * u.transpose();
  if (!f.pad_initialized) {
    const Eigen::Matrix3d R_wb = rotation_from_rpy({f.x[kRoll], f.x[kPitch], f.x[kYaw]});
    const Eigen::Vector3d pad = f.x.segment<3>(kPos) + R_wb * (m.mount.T_body_cam * m.p);
    const Eigen::Matrix3d R_wc = R_wb * m.mount.T_body_cam.linear();
    f.x.segment<3>(kPad) = pad;
    f.P.block<3, kSize>(kPad, 0) = f.P.block<3, kSize>(kPos, 0);
    f.P.block<kSize, 3>(0, kPad) = f.P.block<kSize, 3>(0, kPos);
    f.P.block<3, 3>(kPad, kPad) = f.P.block<3, 3>(kPos, kPos) + R_wc * R_cam * R_wc.transpose();
    f.pad_initialized = true;
    ++st.pad_fused;
    return;
  }
  const Eigen::Vector3d h0 = predict_pad_in_cam(f.x, m.mount);
  Eigen::Matrix<double, 3, kSize> H = Eigen::Matrix<double, 3, kSize>::Zero();
  for (int i = 0; i < kFlowBias; ++i) {  // the pad's image does not depend on the flow bias
    if (i >= kVel && i < kRoll) continue;
    if (i == kYawRate) continue;
    EkfVector xp = f.x;
    xp[i] += 1e-6;
    H.col(i) = (predict_pad_in_cam(xp, m.mount) - h0) / 1e-6;
  }
  const Eigen::Vector3d nu = m.p - h0;
  if (update<3>(f, nu, H, R_cam, params_.gate_chi2_3dof, st)) ++st.pad_fused;
}

void Ekf::fuse_visual_displacement(Filter& f, const Measurement& m, EkfStats& st) const {
  if (m.new_scale_std > 0) {
    f.x[kVisualScale] = 0.0;
    f.P.row(kVisualScale).setZero();
    f.P.col(kVisualScale).setZero();
    f.P(kVisualScale, kVisualScale) = m.new_scale_std * m.new_scale_std;
  }
  if (m.t_from_ns >= 0 && m.t_from_ns == f.clone_t_ns) {
    // h = (1 + k) (p - p_clone): the displacement since the clone, through the scale error.
    const Eigen::Vector3d dp = f.x.segment<3>(kPos) - f.x.segment<3>(kClone);
    const double g = 1.0 + f.x[kVisualScale];
    Eigen::Matrix<double, 3, kSize> H = Eigen::Matrix<double, 3, kSize>::Zero();
    H.block<3, 3>(0, kPos) = g * Eigen::Matrix3d::Identity();
    H.block<3, 3>(0, kClone) = -g * Eigen::Matrix3d::Identity();
    H.col(kVisualScale) = dp;
    const Eigen::Vector3d nu = m.p - g * dp;
    if (update<3>(f, nu, H, Eigen::Matrix3d::Identity() * m.std_m * m.std_m, params_.gate_chi2_3dof, st))
      ++st.visual_displacements_fused;
  } else {
    ++st.visual_chains_started;
  }
  // The clone now holds the position at this measurement's time (for the next displacement).
  f.x.segment<3>(kClone) = f.x.segment<3>(kPos);
  f.P.block<3, kSize>(kClone, 0) = f.P.block<3, kSize>(kPos, 0);
  f.P.block<kSize, 3>(0, kClone) = f.P.block<kSize, 3>(0, kPos);
  f.P.block<3, 3>(kClone, kClone) = f.P.block<3, 3>(kPos, kPos);
  f.clone_t_ns = m.t_ns;
}

void Ekf::fuse(Filter& f, const Measurement& m, EkfStats& st) const {
  switch (m.kind) {
    case Measurement::Kind::kNavdata: fuse_navdata(f, m.nav, st); break;
    case Measurement::Kind::kPad: fuse_pad(f, m, st); break;
    case Measurement::Kind::kVisual: {
      Eigen::Matrix<double, 3, kSize> H = Eigen::Matrix<double, 3, kSize>::Zero();
      H.block<3, 3>(0, kPos).setIdentity();
      const Eigen::Vector3d nu = m.p - f.x.segment<3>(kPos);
      if (update<3>(f, nu, H, Eigen::Matrix3d::Identity() * m.std_m * m.std_m,
                    params_.gate_chi2_3dof, st))
        ++st.visual_fused;
      break;
    }
    case Measurement::Kind::kVisualDisplacement: fuse_visual_displacement(f, m, st); break;
  }
}

void Ekf::advance(TimeNs now_ns) {
  if (!initialized_) return;
  const TimeNs horizon = now_ns - ms_to_ns(params_.commit_horizon_ms);
  while (!pending_.empty() && pending_.front().t_ns <= horizon) {
    predict(base_, pending_.front().t_ns);
    fuse(base_, pending_.front(), stats_);
    pending_.pop_front();
  }
  if (base_.t_ns < horizon) predict(base_, horizon);
  // Keep the command in force at the base time and everything after it.
  while (commands_.size() >= 2 && commands_[1].t_effective_ns <= base_.t_ns) commands_.pop_front();
}

EkfEstimate Ekf::estimate(TimeNs t_ns) const {
  EkfEstimate e;
  if (!initialized_) return e;
  Filter f = base_;
  EkfStats scratch;
  for (const auto& m : pending_) {
    if (m.t_ns > t_ns) break;
    predict(f, m.t_ns);
    fuse(f, m, scratch);
  }
  predict(f, t_ns);
  e.t_ns = f.t_ns;
  e.p_world_m = f.x.segment<3>(kPos);
  e.v_world_mps = f.x.segment<3>(kVel);
  e.attitude_rad = {f.x[kRoll], f.x[kPitch], f.x[kYaw]};
  e.yaw_rate_radps = f.x[kYawRate];
  e.pad_known = f.pad_initialized;
  e.pad_world_m = f.x.segment<3>(kPad);
  e.pad_cov = f.P.block<3, 3>(kPad, kPad);
  e.pos_cov = f.P.block<3, 3>(kPos, kPos);
  e.pad_rel_cov = f.P.block<3, 3>(kPad, kPad) + f.P.block<3, 3>(kPos, kPos) - f.P.block<3, 3>(kPad, kPos) -
                  f.P.block<3, 3>(kPos, kPad);
  e.flow_bias_body_mps = f.x.segment<2>(kFlowBias);
  e.ground_offset_m = f.ground_offset_m;
  e.visual_scale_error = f.x[kVisualScale];
  return e;
}

}  // namespace alight
