#include "alight/mission/runner.h"

#include <chrono>

namespace alight {

MissionRunner::MissionRunner(Drone& drone, const CameraInfo& front, const CameraInfo& bottom,
                             RunnerParams params)
    : drone_(drone),
      params_(std::move(params)),
      ekf_(params_.ekf),
      mission_(params_.mission),
      front_(front, CameraId::kFront, params_.detector),
      bottom_(bottom, CameraId::kBottom, params_.detector) {
  if (params_.use_slam)
    slam_ = std::make_unique<slam::MonocularSlam>(front, ardrone_mount(CameraId::kFront, params_.mission.mount),
                                                  params_.slam);
}

EulerRpy MissionRunner::attitude_at(TimeNs t) const {
  EulerRpy best;
  TimeNs best_dt = -1;
  for (const auto& [tc, a] : attitude_history_) {
    const TimeNs dt = std::abs(tc - t);
    if (best_dt < 0 || dt < best_dt) {
      best_dt = dt;
      best = a;
    }
  }
  return best;
}

void MissionRunner::track_slam(const VideoFrame& f, RunOutcome& out) {
  // The estimator's body pose at the frame's capture time anchors the map at its initialisation.
  const EkfEstimate at_capture = ekf_.estimate(f.t_capture_ns);
  Eigen::Isometry3d prior = Eigen::Isometry3d::Identity();
  prior.linear() = rotation_from_rpy(at_capture.attitude_rad);
  prior.translation() = at_capture.p_world_m;
  const slam::SlamOutput so = slam_->track(f, prior);
  ++out.slam_frames;
  out.slam_max_ms = std::max(out.slam_max_ms, so.tracking_ms);
  if (so.quality == slam::TrackingQuality::kLost) ++out.slam_lost;
  const bool tracking = so.quality == slam::TrackingQuality::kGood || so.quality == slam::TrackingQuality::kWeak;
  if (!tracking || !so.metric) return;  // lost or no scale yet: the filter runs on navdata alone
  ekf_.add_visual_position(f.t_capture_ns, so.T_odom_body.translation(), so.position_std_m);
  ++out.slam_fused;
}

RunOutcome MissionRunner::run() {
  using Clock = std::chrono::steady_clock;
  RunOutcome out;
  mission_.on_transition = [this](const MissionTransition& tr) {
    if (on_transition) on_transition(tr);
  };
  const TimeNs period = ms_to_ns(params_.control_period_ms);
  out.t_start_ns = drone_.now_ns();
  FlightState flight_state = FlightState::kLanded;
  bool navdata_seen = false;
  double battery = 100.0;
  CameraId streaming = drone_.selected_camera();
  TimeNs last_frame_capture = -1;
  bool link_lost = false;
  DroneCommand last_command = DroneCommand::hover_in_place();

  while (true) {
    DroneInputs in = drone_.spin(period);
    const auto t_wall0 = Clock::now();
    double callback_ms = 0.0;
    if (on_inputs) {  // observers do not count toward the control deadline
      on_inputs(in);
      callback_ms += std::chrono::duration<double, std::milli>(Clock::now() - t_wall0).count();
    }
    const TimeNs now = drone_.now_ns();
    link_lost |= in.link_lost;
    for (const auto& m : in.navdata) {
      ekf_.add_navdata(m);
      flight_state = m.flight_state;
      battery = m.battery_percent;
      navdata_seen = true;
      attitude_history_.emplace_back(m.t_capture_ns, m.attitude_rad);
      if (slam_) slam_->add_navdata(m);
    }
    while (attitude_history_.size() > 200) attitude_history_.pop_front();

    // Perception on every frame that arrived; the best verified pad of each frame is a sighting.
    std::vector<PadSighting> sightings;
    for (const auto& f : in.frames) {
      ++out.frames;
      streaming = f.camera;
      last_frame_capture = f.t_capture_ns;
      if (slam_ && f.camera == CameraId::kFront && ekf_.initialized()) track_slam(f, out);
      PadDetector& det = f.camera == CameraId::kFront ? front_ : bottom_;
      DetectContext ctx;
      ctx.attitude = attitude_at(f.t_capture_ns);
      const DetectResult r = det.detect(f.image, ctx);
      if (on_frame) {  // observers (reports) do not count toward the control deadline
        const auto t_cb = Clock::now();
        on_frame({&f, &r, &det, mission_.state()});
        callback_ms += std::chrono::duration<double, std::milli>(Clock::now() - t_cb).count();
      }
      if (r.detections.empty()) continue;
      const PadDetection& d = r.detections.front();
      if (d.match_score < params_.min_match_score) continue;
      ++out.frames_with_pad;
      PadSighting s;
      s.t_capture_ns = f.t_capture_ns;
      s.camera = f.camera;
      s.p_pad_in_cam = d.center_cam_m;
      s.match_score = d.match_score;
      s.travel_distance_m = d.travel ? d.travel->travel_distance_m : 0.0;
      sightings.push_back(s);
      // Fused after the mission step (which may reset the landmark first), see below.
      (void)f;
    }

    MissionInputs mi;
    mi.estimate = ekf_.estimate(now + ms_to_ns(params_.ekf.control_delay_ms));
    mi.flight_state = flight_state;
    mi.navdata_seen = navdata_seen;
    mi.streaming_camera = streaming;
    mi.last_frame_capture_ns = last_frame_capture;
    mi.sightings = sightings;
    mi.link_lost = link_lost;
    mi.battery_percent = battery;
    const MissionOutput mo = mission_.step(mi, now);

    if (mo.reset_pad_landmark) ekf_.reset_pad();
    for (const auto& s : sightings) {
      const CameraMount mount = ardrone_mount(s.camera, params_.mission.mount);
      ekf_.add_pad_observation(s.t_capture_ns, now, mount, s.p_pad_in_cam);
    }
    if (mo.takeoff) drone_.takeoff();
    if (mo.land) drone_.land();
    if (mo.select_camera && *mo.select_camera != drone_.selected_camera()) drone_.select_camera(*mo.select_camera);
    drone_.set_command(mo.command);
    ekf_.add_command(now, mo.command);
    ekf_.advance(now);
    last_command = mo.command;

    const double cycle_ms =
        std::chrono::duration<double, std::milli>(Clock::now() - t_wall0).count() - callback_ms;
    out.max_cycle_ms = std::max(out.max_cycle_ms, cycle_ms);
    ++out.cycles;
    if (cycle_ms > params_.control_period_ms) ++out.cycles_over_deadline;
    if (on_cycle) {
      CycleRecord rec;
      rec.t_ns = now;
      rec.state = mission_.state();
      rec.estimate = mi.estimate;
      rec.setpoint = mission_.setpoint();
      rec.command = mo.command;
      rec.cycle_ms = cycle_ms;
      rec.sightings = static_cast<int>(sightings.size());
      on_cycle(rec);
    }
    if (mo.done || ns_to_s(now - out.t_start_ns) > params_.max_duration_s) break;
  }
  out.t_end_ns = drone_.now_ns();
  out.landed = mission_.state() == MissionState::kLanded;
  out.aborted = mission_.aborted() || !out.landed;
  out.abort_reason = mission_.aborted() ? mission_.abort_reason()
                     : out.landed       ? ""
                                        : "mission did not finish in time";
  out.approach_end_ns = mission_.approach_end_ns();
  out.travel_distance_m = mission_.confirmed_travel_distance_m();
  out.transitions = mission_.transitions();
  out.ekf_stats = ekf_.stats();
  if (slam_) out.slam_stats = slam_->stats();
  (void)last_command;
  return out;
}

}  // namespace alight
