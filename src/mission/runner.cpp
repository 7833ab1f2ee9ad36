#include "alight/mission/runner.h"

#include <time.h>

#include <algorithm>
#include <chrono>

#include "alight/core/stats.h"
#include "alight/core/thread_priority.h"
#include "alight/mission/perception_pipeline.h"

namespace alight {

MissionRunner::MissionRunner(Drone& drone, const CameraInfo& front, const CameraInfo& bottom,
                             RunnerParams params)
    : drone_(drone),
      params_(std::move(params)),
      ekf_(params_.ekf),
      front_tilt_(params_.front_tilt),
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

namespace {
// Prior std of the relative error of a new map's scale (its first estimate comes from the
// navdata baseline of the initialisation or a few navdata pairs).
constexpr double kSlamScalePriorStd = 0.3;
// The SLAM's scale counts as measured against the landpad with this many landpad pairs among its
// inliers and a relative std below kLandpadScaleMaxRelStd; its std is never taken below
// kLandpadScaleMinRelStd (the pad's radius is known to ~0.5 %, the conic pose's depth to ~0.5 %).
constexpr int kMinLandpadPairs = 2;
constexpr double kLandpadScaleMaxRelStd = 0.05;
constexpr double kLandpadScaleMinRelStd = 0.007;
}  // namespace

void MissionRunner::fuse_slam(const slam::SlamOutput& so, RunOutcome& out) {
  ++out.slam_frames;
  out.slam_max_ms = std::max(out.slam_max_ms, so.tracking_ms);
  if (so.quality == slam::TrackingQuality::kLost) ++out.slam_lost;
  const bool tracking = so.quality == slam::TrackingQuality::kGood || so.quality == slam::TrackingQuality::kWeak;
  slam_tracking_ = tracking;
  if (!tracking) {
    slam_last_ = {};
    return;  // lost: the filter runs on navdata alone
  }
  slam_last_.t_capture_ns = so.t_capture_ns;
  slam_last_.map_id = so.map_id;
  slam_last_.c_map = so.T_map_cam.translation();
  slam_last_.slam_m_per_unit = so.scale_m_per_unit;
  if (params_.slam_as_displacement) {
    if (!so.displacement_anchor) return;  // between two anchors: nothing to fuse
    // The displacement since the previous output; the filter checks that it holds that output's
    // clone (else, after a loss, this one only starts a new chain). Fused from the map's first
    // frames, metric or not: the displacements go in through one scale per map (the SLAM's scale
    // when the map's first anchor came), and the filter learns that scale's error (kVisualScale,
    // restarted with a wide prior for every new map) from the pad sightings, the sonar and the
    // flow, instead of taking the SLAM's navdata-based estimate as metric.
    const bool new_map = so.map_id != slam_map_id_;
    double new_scale_std = 0.0;
    if (new_map) {
      slam_map_id_ = so.map_id;
      slam_ref_scale_ = so.scale_m_per_unit;
      slam_ref_landpad_pairs_ = 0;
      new_scale_std = kSlamScalePriorStd;
    }
    // A scale measured against the pad (pairs of SLAM and conic-pose displacements of the same
    // frames) is far better than what the filter learns from the flow: restart the filter's scale
    // error on it, with its std, each time a new landpad pair came in, and from then on each time
    // the SLAM's estimate moved (a navdata pair joined the landpad-backed estimate): the filter
    // follows the SLAM's scale instead of drifting toward the flow's own per-flight scale error
    // through its walk. `alight eval land --runs 12 --envelope wide --seed 1001 --no-baseline`:
    // navigation error 3.4 -> 2.8 cm (the SLAM's scale as fused 2.3 -> 1.6 %); `--envelope far
    // --seed 11 --runs 10`: 2.4 -> 2.3 cm.
    const bool moved =
        slam_ref_landpad_pairs_ >= kMinLandpadPairs && so.scale_m_per_unit != slam_ref_scale_;
    if (so.scale_landpad_pairs >= kMinLandpadPairs &&
        (so.scale_landpad_pairs > slam_ref_landpad_pairs_ || moved) &&
        so.scale_rel_std < kLandpadScaleMaxRelStd) {
      slam_ref_scale_ = so.scale_m_per_unit;
      slam_ref_landpad_pairs_ = so.scale_landpad_pairs;
      new_scale_std = std::max(so.scale_rel_std, kLandpadScaleMinRelStd);
    }
    const double to_ref = slam_ref_scale_ / so.scale_m_per_unit;
    ekf_.add_visual_displacement(so.t_capture_ns, so.displacement_from_ns, to_ref * so.displacement_odom_m,
                                 to_ref * so.displacement_std_m, new_scale_std);
  } else {
    if (!so.metric) return;  // no scale yet
    ekf_.add_visual_position(so.t_capture_ns, so.T_odom_body.translation(), so.position_std_m);
  }
  ++out.slam_fused;  // (displacements: the anchors fused)
}

namespace {
// CPU time of the calling thread (what the cycle itself costs, whatever else runs), ms.
double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}
}  // namespace

RunOutcome MissionRunner::run() {
  using Clock = std::chrono::steady_clock;
  using Ms = std::chrono::duration<double, std::milli>;
  RunOutcome out;
  mission_.on_transition = [this](const MissionTransition& tr) {
    if (on_transition) on_transition(tr);
  };
  // Priority first: the perception worker is made relative to it.
  const int nice_before = this_thread_nice();
  const bool boosted = !drone_.lockstep() && params_.realtime_nice_boost > 0 &&
                       set_this_thread_nice(std::max(nice_before - params_.realtime_nice_boost, -20));
  out.control_thread_nice = this_thread_nice();
  PerceptionPipelineParams pp;
  pp.lockstep = drone_.lockstep();
  auto pipeline = std::make_unique<PerceptionPipeline>(front_, bottom_, slam_.get(), pp);
  if (on_frame)
    pipeline->on_result = [this](const PerceptionResult& r, const PadDetector& det) {
      on_frame({&r.frame, &r.detect, &det, r.mission_state});
    };
  const TimeNs period = ms_to_ns(params_.control_period_ms);
  out.t_start_ns = drone_.now_ns();
  FlightState flight_state = FlightState::kLanded;
  bool navdata_seen = false;
  double battery = 100.0;
  CameraId streaming = drone_.selected_camera();
  TimeNs last_frame_capture = -1;
  bool link_lost = false;

  while (true) {
    DroneInputs in = drone_.spin(period);
    const auto t_wall0 = Clock::now();
    double excluded_ms = 0.0;  // observers and the lockstep wait do not count toward the deadline
    if (on_inputs) {
      on_inputs(in);
      excluded_ms += Ms(Clock::now() - t_wall0).count();
    }
    const double cpu0_ms = thread_cpu_ms();
    CycleCpuProfile prof;
    double cpu_mark = cpu0_ms;
    auto lap = [&](double& step_ms) {  // CPU since the last lap, into one step of the profile
      const double c = thread_cpu_ms();
      step_ms = c - cpu_mark;
      cpu_mark = c;
    };
    const TimeNs now = drone_.now_ns();
    link_lost |= in.link_lost;
    for (const auto& m : in.navdata) {
      ekf_.add_navdata(m);
      flight_state = m.flight_state;
      battery = m.battery_percent;
      navdata_seen = true;
      attitude_history_.emplace_back(m.t_capture_ns, m.attitude_rad);
    }
    while (attitude_history_.size() > 200) attitude_history_.pop_front();
    pipeline->submit_navdata(in.navdata);
    lap(prof.navdata_ms);

    // What the perception thread finished (lockstep: everything submitted in earlier cycles).
    const auto t_wait0 = Clock::now();
    const std::vector<PerceptionResult> results = pipeline->collect();
    if (pp.lockstep) excluded_ms += Ms(Clock::now() - t_wait0).count();
    lap(prof.collect_ms);
    // The frames that arrived go to the perception thread now; their results (pad sightings,
    // SLAM positions) come back in a later cycle, with their capture times.
    for (auto& f : in.frames) {
      ++out.frames;
      streaming = f.camera;
      last_frame_capture = f.t_capture_ns;
      PerceptionJob job;
      job.attitude_at_capture = attitude_at(f.t_capture_ns);
      job.mission_state = mission_.state();
      if (slam_ && f.camera == CameraId::kFront && ekf_.initialized()) {
        // The estimator's body pose at the capture time anchors the map at its initialisation.
        const EkfEstimate at_capture = ekf_.estimate(f.t_capture_ns);
        Eigen::Isometry3d prior = Eigen::Isometry3d::Identity();
        prior.linear() = rotation_from_rpy(at_capture.attitude_rad);
        prior.translation() = at_capture.p_world_m;
        job.prior_T_odom_body = prior;
      }
      job.frame = std::move(f);
      pipeline->submit(std::move(job), now);
    }
    lap(prof.submit_ms);

    // The best verified pad of each frame is a sighting.
    std::vector<PadSighting> sightings;
    for (const auto& r : results) {
      if (r.slam) fuse_slam(*r.slam, out);
      if (r.detect.detections.empty()) continue;
      const PadDetection& d = r.detect.detections.front();
      if (d.match_score < params_.min_match_score) continue;
      ++out.frames_with_pad;
      PadSighting s;
      s.t_capture_ns = r.frame.t_capture_ns;
      s.camera = r.frame.camera;
      s.p_pad_in_cam = d.center_cam_m;
      s.normal_cam = d.normal_cam;
      s.match_score = d.match_score;
      s.travel_distance_m = d.travel ? d.travel->travel_distance_m : 0.0;
      sightings.push_back(s);  // fused after the mission step (which may reset the landmark first)
    }

    lap(prof.results_ms);

    MissionInputs mi;
    mi.estimate = ekf_.estimate(now + ms_to_ns(params_.ekf.control_delay_ms));
    mi.flight_state = flight_state;
    mi.navdata_seen = navdata_seen;
    mi.streaming_camera = streaming;
    mi.last_frame_capture_ns = last_frame_capture;
    mi.sightings = sightings;
    mi.link_lost = link_lost;
    mi.battery_percent = battery;
    mi.slam_map_needed = slam_ && !slam_tracking_;
    const MissionOutput mo = mission_.step(mi, now);
    lap(prof.mission_ms);

    if (mo.reset_pad_landmark) ekf_.reset_pad();
    for (std::size_t i = 0; i < sightings.size(); ++i) {
      if (std::find(mo.ignored_sightings.begin(), mo.ignored_sightings.end(), i) !=
          mo.ignored_sightings.end())
        continue;
      const PadSighting& s = sightings[i];
      CameraMount mount = ardrone_mount(s.camera, params_.mission.mount);
      if (s.camera == CameraId::kFront) {
        front_tilt_.add(s.normal_cam, rotation_from_rpy(attitude_at(s.t_capture_ns)), mount);
        // With the SLAM only: its scale pairs use the pad sightings (see correct_front_tilt).
        if (params_.correct_front_tilt && slam_) mount = front_tilt_.corrected(mount);
      }
      ekf_.add_pad_observation(s.t_capture_ns, now, mount, s.p_pad_in_cam);
    }
    lap(prof.fuse_pad_ms);
    if (mo.takeoff) drone_.takeoff();
    if (mo.land) drone_.land();
    if (mo.select_camera && *mo.select_camera != drone_.selected_camera()) drone_.select_camera(*mo.select_camera);
    drone_.set_command(mo.command);
    ekf_.add_command(now, mo.command);
    ekf_.advance(now);
    lap(prof.command_ms);

    const double cycle_ms = Ms(Clock::now() - t_wall0).count() - excluded_ms;
    out.max_cycle_ms = std::max(out.max_cycle_ms, cycle_ms);
    if (const double cpu_ms = cpu_mark - cpu0_ms; cpu_ms > out.max_cycle_cpu_ms || out.cycles == 0) {
      prof.t_ns = now;
      prof.state = mission_.state();
      prof.navdata = static_cast<int>(in.navdata.size());
      prof.frames = static_cast<int>(in.frames.size());
      prof.results = static_cast<int>(results.size());
      prof.wall_ms = cycle_ms;
      out.max_cycle_cpu_ms = cpu_ms;
      out.slowest_cycle = prof;
    }
    ++out.cycles;
    if (cycle_ms > params_.control_period_ms) ++out.cycles_over_deadline;
    if (on_cycle) {
      CycleRecord rec;
      rec.t_ns = now;
      rec.state = mission_.state();
      rec.estimate = mi.estimate;
      rec.estimate_now = ekf_.estimate(now);
      rec.setpoint = mission_.setpoint();
      rec.command = mo.command;
      rec.cycle_ms = cycle_ms;
      rec.sightings = static_cast<int>(sightings.size());
      rec.slam = slam_last_;
      if (rec.slam.t_capture_ns >= 0)
        rec.slam.fused_m_per_unit = params_.slam_as_displacement
                                        ? slam_ref_scale_ / (1.0 + rec.estimate_now.visual_scale_error)
                                        : rec.slam.slam_m_per_unit;
      on_cycle(rec);
    }
    if (mo.done || ns_to_s(now - out.t_start_ns) > params_.max_duration_s) break;
  }
  const PerceptionStats ps = pipeline->stats();
  pipeline.reset();  // joins the worker: the SLAM is ours again
  if (boosted) set_this_thread_nice(nice_before);
  out.perception_frames_dropped = ps.frames_dropped;
  out.perception_ms_max = ps.processing_ms_max;
  out.perception_ms_median = median(ps.processing_ms);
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
  out.front_tilt_rad = front_tilt_.misalignment_rad();
  if (slam_) out.slam_stats = slam_->stats();
  return out;
}

}  // namespace alight
