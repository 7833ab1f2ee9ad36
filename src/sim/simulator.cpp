#include "alight/sim/simulator.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "alight/ardrone/h264.h"

namespace alight {

std::string SensorParams::validate() const {
  if (!(physics_step_ms > 0 && physics_step_ms <= 20)) return "physics_step_ms must be in (0, 20]";
  if (!(navdata_rate_hz > 0 && sonar_rate_hz > 0 && camera_fps > 0)) return "sensor rates must be positive";
  if (navdata_delay_ms < 0 || video_delay_ms < 0 || command_delay_ms < 0 || camera_switch_ms < 0)
    return "delays must not be negative";
  if (video_h264_kbps < 0) return "video_h264_kbps must be >= 0 (0: off)";
  if (!(drone_shadow >= 0 && drone_shadow <= 1)) return "drone_shadow must be in [0, 1]";
  if (!(drone_shadow_radius_m > 0)) return "drone_shadow_radius_m must be positive";
  if (!(camera_misalignment_std_deg >= 0 && camera_misalignment_std_deg <= 10))
    return "camera_misalignment_std_deg must be in [0, 10]";
  return {};
}

Simulator::Simulator(SimParams params, CameraInfo front, CameraInfo bottom,
                     std::shared_ptr<SceneImager> imager)
    : params_(std::move(params)),
      front_(std::move(front)),
      bottom_(std::move(bottom)),
      imager_(std::move(imager)),
      model_(params_.flight,
             [im = imager_.get()](double x, double y) { return im ? im->ground_height(x, y) : 0.0; }),
      rng_(params_.seed),
      step_ns_(ms_to_ns(params_.sensors.physics_step_ms)),
      requested_camera_(params_.initial_camera),
      streaming_camera_(params_.initial_camera) {
  model_.reset(params_.start);
  if (params_.sensors.video_h264_kbps > 0 && params_.render_frames) {
    // One stream carries both cameras (the drone's 640 x 360 for either).
    if (front_.width != bottom_.width || front_.height != bottom_.height)
      throw std::runtime_error("simulator video: the H.264 stream needs both cameras at one size");
    ardrone::H264EncoderParams ep;
    ep.width = front_.width;
    ep.height = front_.height;
    ep.fps = static_cast<int>(std::lround(params_.sensors.camera_fps));
    ep.keyframe_interval = ep.fps;
    ep.bitrate_bps = params_.sensors.video_h264_kbps * 1000;
    auto codec = ardrone::H264RoundTrip::create(ep);
    if (!codec) throw std::runtime_error("simulator video: " + codec.error());
    codec_ = std::move(*codec);
  }
  std::normal_distribution<double> n01(0.0, 1.0);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  // The magnetometer heading starts anywhere (ardrone2.md): an arbitrary offset per run.
  yaw_offset_rad_ = (u01(rng_) * 2.0 - 1.0) * kPi;
  velocity_scale_ = 1.0 + params_.sensors.velocity_scale_error_std * n01(rng_);
  velocity_bias_ = params_.sensors.velocity_bias_std_mps * Eigen::Vector2d(n01(rng_), n01(rng_));
  gyro_bias_radps_ = deg2rad(params_.sensors.gyro_bias_std_dps) * Eigen::Vector3d(n01(rng_), n01(rng_), n01(rng_));
  next_frame_ns_ = ms_to_ns(1000.0 / params_.sensors.camera_fps);
  // The cameras' misalignment from a generator of its own, so that every other draw of a run
  // stays what it was with the cameras mounted exactly.
  std::mt19937_64 mount_rng(params_.seed ^ 0x6d6f756e74ull);
  std::normal_distribution<double> mount_n01(0.0, 1.0);
  const double sd = deg2rad(params_.sensors.camera_misalignment_std_deg);
  for (Eigen::Vector3d* v :
       {&params_.mount.front_misalignment_rad, &params_.mount.bottom_misalignment_rad})
    for (int k = 0; k < 3; ++k) (*v)[k] += sd * mount_n01(mount_rng);
}

void Simulator::set_command(const DroneCommand& u) {
  uplink_.push_back({t_ns_ + ms_to_ns(params_.sensors.command_delay_ms), UplinkKind::kCommand, u});
}
void Simulator::takeoff() {
  uplink_.push_back({t_ns_ + ms_to_ns(params_.sensors.command_delay_ms), UplinkKind::kTakeoff, {}});
}
void Simulator::land() {
  uplink_.push_back({t_ns_ + ms_to_ns(params_.sensors.command_delay_ms), UplinkKind::kLand, {}});
}
void Simulator::emergency() {
  uplink_.push_back({t_ns_ + ms_to_ns(params_.sensors.command_delay_ms), UplinkKind::kEmergency, {}});
}

void Simulator::select_camera(CameraId id) {
  if (id == requested_camera_) return;
  requested_camera_ = id;
  // video:video_channel takes effect on the drone after the uplink delay, then the encoder
  // restarts: no frames until the switch completes.
  camera_ready_ns_ = t_ns_ + ms_to_ns(params_.sensors.command_delay_ms + params_.sensors.camera_switch_ms);
}

Eigen::Isometry3d Simulator::T_world_body() const {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = rotation_from_rpy(truth().attitude_rad);
  T.translation() = truth().p_world_m;
  return T;
}

Eigen::Isometry3d Simulator::T_world_cam(CameraId id) const {
  return T_world_body() * ardrone_mount(id, params_.mount).T_body_cam;
}

double Simulator::delay_ns(double delay_ms, double jitter_ms) {
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  return static_cast<double>(ms_to_ns(delay_ms + jitter_ms * u01(rng_)));
}

DroneInputs Simulator::spin(TimeNs dt_ns) {
  const TimeNs t_end = t_ns_ + dt_ns;
  while (t_ns_ + step_ns_ <= t_end) physics_step();
  DroneInputs in;
  auto take = [this](auto& pending, auto& out) {
    auto it = pending.begin();
    while (it != pending.end() && it->t_arrival_ns <= t_ns_) ++it;
    out.insert(out.end(), std::make_move_iterator(pending.begin()), std::make_move_iterator(it));
    pending.erase(pending.begin(), it);
  };
  take(pending_navdata_, in.navdata);
  take(pending_frames_, in.frames);
  return in;
}

void Simulator::physics_step() {
  // Uplink messages that reached the drone by now.
  while (!uplink_.empty() && uplink_.front().t_arrival_ns <= t_ns_) {
    const Uplink& m = uplink_.front();
    switch (m.kind) {
      case UplinkKind::kCommand: model_.command(m.u, m.t_arrival_ns); break;
      case UplinkKind::kTakeoff: model_.takeoff(m.t_arrival_ns); break;
      case UplinkKind::kLand: model_.land(m.t_arrival_ns); break;
      case UplinkKind::kEmergency: model_.emergency(m.t_arrival_ns); break;
    }
    uplink_.pop_front();
  }
  const double dt = ns_to_s(step_ns_);
  // Gusts: first-order filtered white noise around the mean wind.
  std::normal_distribution<double> n01(0.0, 1.0);
  const auto& w = params_.wind;
  if (w.gust_std_mps > 0) {
    const double a = std::exp(-dt / w.gust_time_constant_s);
    const double s = w.gust_std_mps * std::sqrt(1.0 - a * a);
    gust_ = a * gust_ + s * Eigen::Vector2d(n01(rng_), n01(rng_));
  }
  model_.step(t_ns_, dt, w.mean_mps + gust_);
  t_ns_ += step_ns_;
  yaw_drift_rad_ += deg2rad(params_.sensors.yaw_drift_deg_per_sqrt_s) * std::sqrt(dt) * n01(rng_);

  if (t_ns_ >= next_sonar_ns_) {
    const auto& s = truth();
    const double below = imager_ ? imager_->ground_height(s.p_world_m.x(), s.p_world_m.y()) : 0.0;
    const double tilt = std::acos(std::clamp(rotation_from_rpy(s.attitude_rad)(2, 2), -1.0, 1.0));
    double range = (s.p_world_m.z() - below) / std::max(0.2, std::cos(tilt));
    range += params_.sensors.sonar_noise_m * n01(rng_);
    last_sonar_m_ = std::clamp(range, params_.sensors.sonar_min_m, params_.sensors.sonar_max_m);
    sonar_fresh_ = true;
    next_sonar_ns_ += s_to_ns(1.0 / params_.sensors.sonar_rate_hz);
  }
  if (t_ns_ >= next_navdata_ns_) {
    emit_navdata();
    next_navdata_ns_ += s_to_ns(1.0 / params_.sensors.navdata_rate_hz);
  }
  if (t_ns_ >= next_frame_ns_) {
    emit_frame();
    next_frame_ns_ += s_to_ns(1.0 / params_.sensors.camera_fps);
  }
}

NavdataMessage Simulator::make_navdata() {
  const auto& s = truth();
  const auto& p = params_.sensors;
  std::normal_distribution<double> n01(0.0, 1.0);
  NavdataMessage m;
  m.t_capture_ns = t_ns_;
  m.sequence = ++navdata_seq_;
  m.flight_state = s.flight_state;
  m.battery_percent = s.battery_percent;
  const double att_sigma = deg2rad(p.attitude_noise_deg);
  m.attitude_rad.roll = s.attitude_rad.roll + att_sigma * n01(rng_);
  m.attitude_rad.pitch = s.attitude_rad.pitch + att_sigma * n01(rng_);
  m.attitude_rad.yaw = wrap_angle(s.attitude_rad.yaw + yaw_offset_rad_ + yaw_drift_rad_ + att_sigma * n01(rng_));
  // Body rates (approximation: attitude rates are small except yaw).
  m.gyro_body_radps = Eigen::Vector3d(0, 0, s.yaw_rate_radps) + gyro_bias_radps_ +
                      deg2rad(p.gyro_noise_dps) * Eigen::Vector3d(n01(rng_), n01(rng_), n01(rng_));
  // Optical-flow velocity in the body frame: noisy, biased, worse over plain ground, and not
  // available on the ground.
  const Eigen::Matrix3d R_wb = rotation_from_rpy(s.attitude_rad);
  Eigen::Vector3d v_body = R_wb.transpose() * s.v_world_mps;
  const double texture = imager_ ? imager_->ground_texture(s.p_world_m.x(), s.p_world_m.y()) : 1.0;
  const double sigma = p.velocity_noise_mps + (1.0 - texture) * (p.velocity_noise_plain_mps - p.velocity_noise_mps);
  for (int i = 0; i < 2; ++i)
    v_body[i] = velocity_scale_ * v_body[i] + velocity_bias_[i] + sigma * n01(rng_);
  if (s.flight_state == FlightState::kLanded) v_body.setZero();
  m.velocity_body_mps = v_body;
  m.altitude_m = last_sonar_m_;
  if (s.flight_state == FlightState::kLanded) {
    m.altitude_m = 0.0;  // the AR.Drone reports no altitude on the ground
    sonar_fresh_ = false;
  }
  if (sonar_fresh_) {
    m.sonar_altitude_m = last_sonar_m_;
    sonar_fresh_ = false;
  }
  std::uint32_t flags = 0;
  if (s.flight_state != FlightState::kLanded && s.flight_state != FlightState::kEmergency)
    flags |= state_bits::kFlying;
  if (s.flight_state == FlightState::kEmergency) flags |= state_bits::kEmergency;
  if (s.battery_percent < 20.0) flags |= state_bits::kLowBattery;
  if (model_.watchdog_tripped() || model_.seconds_since_command(t_ns_) > 0.25) flags |= state_bits::kComWatchdog;
  m.state_flags = flags;
  return m;
}

void Simulator::emit_navdata() {
  NavdataMessage m = make_navdata();
  m.t_arrival_ns = m.t_capture_ns + static_cast<TimeNs>(delay_ns(params_.sensors.navdata_delay_ms,
                                                                 params_.sensors.navdata_jitter_ms));
  // Keep arrival order monotonic (a UDP stream can reorder, the driver drops stale ones).
  if (!pending_navdata_.empty())
    m.t_arrival_ns = std::max(m.t_arrival_ns, pending_navdata_.back().t_arrival_ns);
  pending_navdata_.push_back(std::move(m));
}

Simulator::~Simulator() = default;

void Simulator::emit_frame() {
  if (t_ns_ < camera_ready_ns_) return;  // stream switching
  streaming_camera_ = requested_camera_;
  if (!params_.render_frames || !imager_) return;
  VideoFrame f;
  f.t_capture_ns = t_ns_;
  f.frame_number = ++frame_number_;
  f.camera = streaming_camera_;
  imager_->render(streaming_camera_, T_world_cam(streaming_camera_), f.image);
  ++frames_rendered_;
  apply_effects(f.image, streaming_camera_);
  if (codec_) {
    // The stream restarts with an IDR frame at a camera switch, as the drone's does.
    if (codec_camera_ && *codec_camera_ != streaming_camera_) codec_->request_keyframe();
    codec_camera_ = streaming_camera_;
    auto picture = codec_->pass(f.image);
    if (!picture) throw std::runtime_error("simulator video: " + picture.error());
    if (picture->empty()) {  // zero latency gives one picture per frame; none: not delivered
      ++frames_lost_in_codec_;
      return;
    }
    f.image = std::move(*picture);
  }
  f.t_arrival_ns = f.t_capture_ns + static_cast<TimeNs>(delay_ns(params_.sensors.video_delay_ms,
                                                                 params_.sensors.video_jitter_ms));
  if (!pending_frames_.empty())
    f.t_arrival_ns = std::max(f.t_arrival_ns, pending_frames_.back().t_arrival_ns);
  pending_frames_.push_back(std::move(f));
}

void Simulator::apply_drone_shadow(cv::Mat& img, CameraId id) {
  const auto& p = params_.sensors;
  const CameraInfo& cam = camera_info(id);
  if (img.cols != cam.width || img.rows != cam.height || img.type() != CV_8UC1) return;
  std::vector<float>& rays = rays_[id == CameraId::kFront ? 0 : 1];
  if (rays.empty()) {
    rays.resize(static_cast<size_t>(cam.width) * cam.height * 2);
    for (int v = 0; v < cam.height; ++v)
      for (int u = 0; u < cam.width; ++u) {
        const Eigen::Vector2d xn = cam.pixel_to_normalized({u, v});
        rays[(static_cast<size_t>(v) * cam.width + u) * 2] = static_cast<float>(xn.x());
        rays[(static_cast<size_t>(v) * cam.width + u) * 2 + 1] = static_cast<float>(xn.y());
      }
  }
  const Eigen::Isometry3d T_wc = T_world_cam(id);
  const Eigen::Vector3d c = T_wc.translation();
  const Eigen::Matrix3d R = T_wc.linear();
  const Eigen::Vector3d& L = p.shadow_light_world_m;
  const Eigen::Vector3d drone = truth().p_world_m;
  if (!(L.z() > drone.z())) return;  // the light is not above the drone: no shadow below it
  const double r = p.drone_shadow_radius_m, soft = 0.02;
  // How much of the light pixel (u, v)'s ground point loses to the drone, 0..1.
  auto shade_at = [&](int u, int v) {
    const float* xn = &rays[(static_cast<size_t>(v) * cam.width + u) * 2];
    const Eigen::Vector3d d = R * Eigen::Vector3d(xn[0], xn[1], 1.0);
    if (!(d.z() < -1e-6)) return 0.0;  // looking up: no ground
    // The ground where the ray lands (floor, then the height found there, twice: box tops).
    double zg = 0.0;
    Eigen::Vector3d P;
    for (int it = 0; it < 2; ++it) {
      P = c + d * ((zg - c.z()) / d.z());
      zg = imager_->ground_height(P.x(), P.y());
    }
    P = c + d * ((zg - c.z()) / d.z());
    if (!(P.z() < drone.z())) return 0.0;
    // Where the line from there toward the light crosses the drone's height.
    const Eigen::Vector3d Q = P + (L - P) * ((drone.z() - P.z()) / (L.z() - P.z()));
    const double dist = std::hypot(Q.x() - drone.x(), Q.y() - drone.y());
    return std::clamp((r + 0.5 * soft - dist) / soft, 0.0, 1.0);
  };
  // Every 4th pixel first: the shadow's bounding box (grown by one stride), then every pixel
  // inside it (the shadow is tens of pixels wide or more).
  constexpr int kStride = 4;
  int u0 = cam.width, u1 = -1, v0 = cam.height, v1 = -1;
  for (int v = 0; v < cam.height; v += kStride)
    for (int u = 0; u < cam.width; u += kStride)
      if (shade_at(u, v) > 0.0) {
        u0 = std::min(u0, u);
        u1 = std::max(u1, u);
        v0 = std::min(v0, v);
        v1 = std::max(v1, v);
      }
  if (u1 < 0) return;
  u0 = std::max(0, u0 - kStride);
  v0 = std::max(0, v0 - kStride);
  u1 = std::min(cam.width - 1, u1 + kStride);
  v1 = std::min(cam.height - 1, v1 + kStride);
  for (int v = v0; v <= v1; ++v) {
    std::uint8_t* row = img.ptr<std::uint8_t>(v);
    for (int u = u0; u <= u1; ++u) {
      const double shade = shade_at(u, v);
      if (shade > 0.0)
        row[u] = cv::saturate_cast<std::uint8_t>(row[u] * (1.0 - p.drone_shadow * shade));
    }
  }
}

void Simulator::apply_effects(cv::Mat& img, CameraId id) {
  const auto& p = params_.sensors;
  if (p.drone_shadow > 0.0 && imager_) apply_drone_shadow(img, id);
  std::normal_distribution<double> n01(0.0, 1.0);
  // Motion blur: image motion of the centre pixel over the exposure, from the body's rotation
  // and translation (depth taken as the distance to the ground ahead/below).
  const auto& s = truth();
  const CameraInfo& cam = camera_info(id);
  const Eigen::Isometry3d T_wc = T_world_cam(id);
  const Eigen::Matrix3d R_cw = T_wc.linear().transpose();
  const Eigen::Vector3d omega_cam = R_cw * Eigen::Vector3d(0, 0, s.yaw_rate_radps);
  const Eigen::Vector3d v_cam = R_cw * s.v_world_mps;
  const double depth = std::max(0.3, id == CameraId::kBottom ? s.p_world_m.z() : 2.0);
  const double exposure = p.exposure_ms * 1e-3;
  const double du = cam.fx * exposure * (omega_cam.y() + v_cam.x() / depth);
  const double dv = cam.fy * exposure * (-omega_cam.x() + v_cam.y() / depth);
  const double len = std::hypot(du, dv);
  if (len > 0.75) {
    const int k = std::min(31, static_cast<int>(std::ceil(len)) | 1);
    cv::Mat kernel = cv::Mat::zeros(k, k, CV_32F);
    const double c = 0.5 * (k - 1);
    cv::line(kernel, cv::Point2d(c - 0.5 * du * (k - 1) / len, c - 0.5 * dv * (k - 1) / len),
             cv::Point2d(c + 0.5 * du * (k - 1) / len, c + 0.5 * dv * (k - 1) / len), cv::Scalar(1.0));
    const double sum = cv::sum(kernel)[0];
    if (sum > 0) {
      kernel /= sum;
      cv::filter2D(img, img, -1, kernel);
    }
  }
  // Exposure: slow relative gain changes (auto-exposure hunting).
  exposure_gain_ = 1.0 + 0.97 * (exposure_gain_ - 1.0) + 0.25 * p.exposure_drift * n01(rng_);
  // Sensor noise.
  cv::Mat noise(img.size(), CV_16SC(img.channels()));
  cv::RNG cv_rng(rng_());  // seeded from the run's generator: deterministic
  cv_rng.fill(noise, cv::RNG::NORMAL, 0.0, p.image_noise_std);
  cv::Mat f;
  img.convertTo(f, CV_16S, exposure_gain_);
  f += noise;
  f.convertTo(img, img.type());
}

}  // namespace alight
