#pragma once
// A simulated AR.Drone 2.0 behind the Drone interface: flight model, sensors with their own
// rates, noise, biases and delays, and the two cameras rendered by the project's renderer.
//
// Lockstep: spin(dt) advances simulated time in fixed physics steps (default 5 ms, the navdata
// period) and returns what *arrived* at the ground station meanwhile. Every message's
// t_capture_ns is its capture time on the drone; it arrives later by the configured delay.
// Deterministic for a given seed. Ground truth is reachable only through truth(), which the
// mission and the estimator never get (they hold a Drone&).

#include <Eigen/Geometry>
#include <deque>
#include <memory>
#include <optional>
#include <random>
#include <vector>

#include "alight/camera/camera_model.h"
#include "alight/camera/mount.h"
#include "alight/drone/drone.h"
#include "alight/sim/flight_model.h"

namespace alight {
namespace ardrone {
class H264RoundTrip;
}

/// The simulator's eyes: renders the scene seen by a camera at a pose. Implemented over the
/// render module; a seam so tests can use a cheap stand-in.
class SceneImager {
 public:
  SceneImager() = default;
  virtual ~SceneImager() = default;
  SceneImager(const SceneImager&) = delete;
  SceneImager& operator=(const SceneImager&) = delete;
  /// Renders camera `id` at T_world_cam into `out` (CV_8UC1, the camera's size).
  virtual void render(CameraId id, const Eigen::Isometry3d& T_world_cam, cv::Mat& out) = 0;
  /// Height of whatever is below (floor 0, box tops), metres.
  virtual double ground_height(double x_m, double y_m) const = 0;
  /// How well the on-board optical flow works over this point, 0 (plain) .. 1 (rich texture).
  virtual double ground_texture(double x_m, double y_m) const = 0;
};

struct SensorParams {
  double physics_step_ms = 5.0;       ///< lockstep period
  double navdata_rate_hz = 200.0;     ///< full navdata mode
  double navdata_delay_ms = 40.0;     ///< capture -> arrival
  double navdata_jitter_ms = 3.0;     ///< uniform extra delay
  double attitude_noise_deg = 0.15;   ///< per-sample white noise on roll/pitch/yaw
  double yaw_drift_deg_per_sqrt_s = 0.05;  ///< random-walk drift of the heading
  double gyro_noise_dps = 0.5;
  double gyro_bias_std_dps = 0.2;     ///< per-run constant bias of each gyro axis
  double velocity_noise_mps = 0.03;   ///< optical-flow velocity noise over rich texture
  double velocity_noise_plain_mps = 0.15;  ///< ... and over plain ground
  double velocity_scale_error_std = 0.03;  ///< per-run scale error of the flow velocities
  double velocity_bias_std_mps = 0.01;     ///< per-run bias
  /// Per-run misalignment of each camera against its nominal mount, per axis of the camera
  /// (ArdroneMountParams::*_misalignment_rad), drawn on top of SimParams::mount's own [deg].
  double camera_misalignment_std_deg = 0.0;
  double sonar_rate_hz = 25.0;
  double sonar_noise_m = 0.008;
  double sonar_min_m = 0.15;          ///< below this the sonar reads this value
  double sonar_max_m = 6.0;
  double camera_fps = 30.0;
  double video_delay_ms = 75.0;       ///< capture -> arrival (encoding, Wi-Fi, decoding)
  double video_jitter_ms = 8.0;
  double camera_switch_ms = 350.0;    ///< no frames while the stream changes camera
  double exposure_ms = 8.0;           ///< for motion blur
  double image_noise_std = 2.5;       ///< grey levels
  double exposure_drift = 0.04;       ///< slow gain changes (relative std)
  double command_delay_ms = 25.0;     ///< ground station -> drone
  /// > 0: every frame goes through x264 at this bitrate (kbit/s; baseline, zero latency, an IDR
  /// frame every second and at every camera switch, as the emulator streams) and back through
  /// libavcodec's decoder, as a real drone's frames reach the ground station; 0: the rendered
  /// frame as it is (lossless).
  int video_h264_kbps = 0;
  /// > 0: the drone casts a shadow of this relative darkness (0..1) from a point light at
  /// shadow_light_world_m onto whatever is below it (floor, box, pad), a disc of
  /// drone_shadow_radius_m (the indoor hull is 0.52 x 0.45 m) with an edge 2 cm soft; 0: none.
  double drone_shadow = 0.0;
  Eigen::Vector3d shadow_light_world_m{0.4, -0.3, 2.6};
  double drone_shadow_radius_m = 0.25;
  std::string validate() const;
};

struct SimParams {
  FlightModelParams flight;
  SensorParams sensors;
  WindParams wind;
  ArdroneMountParams mount;
  std::uint64_t seed = 1;
  TrueDroneState start;               ///< initial true state (landed or hovering)
  CameraId initial_camera = CameraId::kFront;
  bool render_frames = true;          ///< false: no images (fast tests of the dynamics)
};

class Simulator final : public Drone {
 public:
  /// `imager` may be null when params.render_frames is false.
  Simulator(SimParams params, CameraInfo front, CameraInfo bottom,
            std::shared_ptr<SceneImager> imager);
  ~Simulator() override;

  TimeNs now_ns() const override { return t_ns_; }
  void set_command(const DroneCommand& u) override;
  void takeoff() override;
  void land() override;
  void emergency() override;
  void select_camera(CameraId id) override;
  CameraId selected_camera() const override { return requested_camera_; }
  DroneInputs spin(TimeNs dt_ns) override;
  bool lockstep() const override { return true; }

  /// Ground truth, for evaluation code only.
  const TrueDroneState& truth() const { return model_.state(); }
  Eigen::Isometry3d T_world_body() const;
  Eigen::Isometry3d T_world_cam(CameraId id) const;
  const SimParams& params() const { return params_; }
  const CameraInfo& camera_info(CameraId id) const { return id == CameraId::kFront ? front_ : bottom_; }
  /// Counters for tests and benchmarks.
  std::uint64_t frames_rendered() const { return frames_rendered_; }
  std::uint64_t navdata_sent() const { return navdata_seq_; }
  /// Frames the video codec (SensorParams::video_h264_kbps) gave no picture for (not delivered).
  std::uint64_t frames_lost_in_codec() const { return frames_lost_in_codec_; }

 private:
  enum class UplinkKind { kCommand, kTakeoff, kLand, kEmergency };
  struct Uplink {
    TimeNs t_arrival_ns;
    UplinkKind kind;
    DroneCommand u;
  };
  void physics_step();
  void emit_navdata();
  void emit_frame();
  NavdataMessage make_navdata();
  double delay_ns(double delay_ms, double jitter_ms);
  void apply_effects(cv::Mat& img, CameraId id);
  void apply_drone_shadow(cv::Mat& img, CameraId id);
  /// Per camera, the ideal normalised ray of every pixel (x, y interleaved), for the shadow.
  std::vector<float> rays_[2];

  SimParams params_;
  CameraInfo front_, bottom_;
  std::shared_ptr<SceneImager> imager_;
  FlightModel model_;
  std::mt19937_64 rng_;
  TimeNs t_ns_ = 0;
  TimeNs step_ns_;

  std::deque<Uplink> uplink_;
  DroneCommand last_sent_;
  std::vector<NavdataMessage> pending_navdata_;  ///< sorted by arrival
  std::vector<VideoFrame> pending_frames_;       ///< sorted by arrival

  TimeNs next_navdata_ns_ = 0, next_sonar_ns_ = 0, next_frame_ns_ = 0;
  std::uint32_t navdata_seq_ = 0, frame_number_ = 0;
  std::uint64_t frames_rendered_ = 0;
  double last_sonar_m_ = 0.0;
  bool sonar_fresh_ = false;

  // Per-run sensor errors and slow processes.
  double yaw_offset_rad_ = 0.0, yaw_drift_rad_ = 0.0;
  double velocity_scale_ = 1.0;
  Eigen::Vector3d gyro_bias_radps_ = Eigen::Vector3d::Zero();
  Eigen::Vector2d velocity_bias_ = Eigen::Vector2d::Zero();
  Eigen::Vector2d gust_ = Eigen::Vector2d::Zero();
  double exposure_gain_ = 1.0;

  CameraId requested_camera_, streaming_camera_;
  TimeNs camera_ready_ns_ = 0;

  std::unique_ptr<ardrone::H264RoundTrip> codec_;  ///< SensorParams::video_h264_kbps
  std::optional<CameraId> codec_camera_;           ///< the camera of the last encoded frame
  std::uint64_t frames_lost_in_codec_ = 0;
};

}  // namespace alight
