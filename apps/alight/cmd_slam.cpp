// `alight slam`: the monocular SLAM on a recording's forward-camera frames and navdata, with the
// trajectory error against the recording's ground truth (no alignment but the known start).
// The recording is a simulated one (`alight sim --record`, `alight land --record`) or a real
// drone's raw link traffic (`alight ardrone record`, `alight land --drone ... --record`), whose
// video is decoded as it is replayed; a real drone's has no truth, so only the SLAM's own
// figures are printed and the trajectory is in odom (the start on the floor, the start heading).
#include <fmt/format.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <optional>

#include "alight/ardrone/flight_recording.h"
#include "alight/ardrone/h264.h"
#include "alight/camera/mount.h"
#include "alight/perception/pad_detector.h"
#include "alight/sim/recording.h"
#include "alight/slam/navdata_odometry.h"
#include "alight/slam/slam.h"
#include "cli_util.h"
#include "command.h"
#include "recording_meta.h"

namespace alight::cli {
namespace {

struct SlamArgs {
  std::string recording, calib, trajectory;
  bool json = false, quiet = false, synchronous = false, debug = false;
  std::optional<double> scale_tau_s, scale_horizontal_weight;
  bool no_anchor = false, integrate = false;
  bool no_landpad = false;
  double pad_radius_m = PadDetectorParams{}.pad_radius_m;
  int h264_kbps = 0;  ///< > 0: a simulated recording's frames go through x264 at this bitrate first
};

/// Truth body position at t (linear interpolation; held at the ends).
Eigen::Vector3d truth_position(const std::vector<TruthSample>& truth, TimeNs t) {
  auto it = std::lower_bound(truth.begin(), truth.end(), t, [](const TruthSample& s, TimeNs x) { return s.t_ns < x; });
  if (it == truth.begin()) return it->state.p_world_m;
  if (it == truth.end()) return truth.back().state.p_world_m;
  const auto& a = *(it - 1);
  const auto& b = *it;
  const double f = static_cast<double>(t - a.t_ns) / static_cast<double>(std::max<TimeNs>(1, b.t_ns - a.t_ns));
  return a.state.p_world_m + f * (b.state.p_world_m - a.state.p_world_m);
}

/// True forward-camera centre at t (world), from the truth pose nearest in time.
Eigen::Vector3d truth_camera_centre(const std::vector<TruthSample>& truth, TimeNs t, const CameraMount& mount) {
  auto it = std::lower_bound(truth.begin(), truth.end(), t, [](const TruthSample& s, TimeNs x) { return s.t_ns < x; });
  if (it == truth.end()) --it;
  const Eigen::Matrix3d R_world_body = rotation_from_rpy(it->state.attitude_rad);
  return truth_position(truth, t) + R_world_body * mount.T_body_cam.translation();
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

/// A recording's forward-camera frames, handed to `on_frame` with every navdata message that
/// arrived before each of them handed to `on_navdata` first (the order the live pipeline sees).
/// Either an `alight sim --record` folder (frames.csv + PNGs) or a raw `alight ardrone record`
/// folder, whose H.264 video is decoded as it is replayed (nothing is written to disk).
struct FrameStream {
  std::function<void(const NavdataMessage&)> on_navdata;
  /// Returns an error to stop the run.
  std::function<Status(const VideoFrame&)> on_frame;
};

struct StreamSummary {
  std::size_t frames = 0;   ///< forward-camera frames handed on
  std::size_t navdata = 0;  ///< navdata messages handed on
  std::string source;       ///< one line: what was read
};

Result<StreamSummary> stream_sim_recording(const std::string& dir, const Recording& rec,
                                           const CameraInfo& cam, const FrameStream& out) {
  std::vector<RecordedFrame> frames;
  for (const auto& f : rec.frames)
    if (f.camera == CameraId::kFront) frames.push_back(f);
  if (frames.empty()) return make_error(fmt::format("{}: no forward-camera frames", dir));
  std::stable_sort(frames.begin(), frames.end(),
                   [](const RecordedFrame& x, const RecordedFrame& y) { return x.t_arrival_ns < y.t_arrival_ns; });
  std::vector<NavdataMessage> navdata = rec.navdata;
  std::stable_sort(navdata.begin(), navdata.end(),
                   [](const NavdataMessage& x, const NavdataMessage& y) {
                     return x.t_arrival_ns < y.t_arrival_ns;
                   });
  StreamSummary sum;
  std::size_t nav = 0;
  for (const RecordedFrame& rf : frames) {
    for (; nav < navdata.size() && navdata[nav].t_arrival_ns <= rf.t_arrival_ns; ++nav)
      out.on_navdata(navdata[nav]);
    VideoFrame f;
    f.t_capture_ns = rf.t_capture_ns;
    f.t_arrival_ns = rf.t_arrival_ns;
    f.frame_number = rf.frame_number;
    f.camera = rf.camera;
    if (!std::filesystem::exists(rf.path))
      return make_error(fmt::format("{}: missing frame image", rf.path));
    f.image = cv::imread(rf.path, cv::IMREAD_GRAYSCALE);
    if (f.image.empty())
      return make_error(fmt::format("{}: not a readable image (corrupt PNG?)", rf.path));
    if (f.image.cols != cam.width || f.image.rows != cam.height)
      return make_error(fmt::format("{}: {}x{} image, the calibration is {}x{}", rf.path,
                                    f.image.cols, f.image.rows, cam.width, cam.height));
    if (auto st = out.on_frame(f); !st) return make_error(st.error());
    ++sum.frames;
  }
  sum.navdata = nav;
  sum.source = fmt::format("{} forward frames and {} navdata messages (alight sim --record layout)",
                           sum.frames, sum.navdata);
  return sum;
}

Result<StreamSummary> stream_flight_recording(const std::string& dir, const CameraInfo& cam,
                                              const FrameStream& out) {
  auto rec = ardrone::load_flight_recording(dir);
  if (!rec) return make_error(rec.error());
  if (rec->video.empty()) return make_error(fmt::format("{}: the recording has no video", dir));
  ardrone::ReplayParams rp;
  rp.decoder.initial_camera = recording_start_camera(dir);
  StreamSummary sum;
  std::string error;
  std::size_t bottom_frames = 0;
  ardrone::ReplaySink sink;
  sink.navdata = [&](const ardrone::DecodedNavdata& n, TimeNs) {
    if (!error.empty() || !n.message) return;
    out.on_navdata(*n.message);
    ++sum.navdata;
  };
  sink.frame = [&](VideoFrame f) {
    if (!error.empty()) return;
    if (f.camera != CameraId::kFront) {
      ++bottom_frames;
      return;
    }
    if (f.image.cols != cam.width || f.image.rows != cam.height) {
      error = fmt::format("{}: frame {} is {}x{}, the calibration is {}x{}", dir, f.frame_number,
                          f.image.cols, f.image.rows, cam.width, cam.height);
      return;
    }
    if (auto st = out.on_frame(f); !st) error = st.error();
    ++sum.frames;
  };
  auto st = ardrone::replay_flight_recording(*rec, rp, sink);
  if (!st) return make_error(st.error());
  if (!error.empty()) return make_error(error);
  if (sum.frames == 0)
    return make_error(
        fmt::format("{}: no forward-camera frame decoded ({} bottom-camera frames, {} PaVE frames)",
                    dir, bottom_frames, st->pave.frames));
  sum.source = fmt::format(
      "{} forward frames decoded ({} bottom-camera frames skipped, {} dropped at camera switches, "
      "{} PaVE bytes "
      "skipped) and {} navdata messages ({} bad checksums) from the raw recording",
      sum.frames, bottom_frames, st->decoder.frames_dropped, st->pave.bytes_skipped, sum.navdata,
      st->decoder.navdata.bad_checksums);
  return sum;
}

int run_slam(const SlamArgs& a) {
  std::error_code ec;
  if (!std::filesystem::is_directory(a.recording, ec))
    return fail(fmt::format("{}: no such folder", a.recording));
  const bool raw = ardrone::is_flight_recording_dir(a.recording);
  // A raw recording has no ground truth; a simulated one is read whole first (its truth).
  Recording rec;
  if (!raw) {
    auto r = load_recording(a.recording);
    if (!r) return fail(r.error());
    rec = std::move(*r);
  }
  auto cam = load_camera_info(a.calib.empty() ? default_calibration_path(CameraId::kFront) : a.calib);
  if (!cam) return fail(cam.error());
  slam::SlamParams params;
  params.synchronous_mapping = a.synchronous;
  params.debug_log = a.debug;
  if (a.scale_tau_s) params.scale.recency_tau_s = *a.scale_tau_s;
  if (a.scale_horizontal_weight) params.scale.horizontal_weight = *a.scale_horizontal_weight;
  params.anchor_first_view = !a.no_anchor;
  params.integrate_output = a.integrate;
  if (auto err = params.validate(); !err.empty()) return fail(err);
  const CameraMount mount = ardrone_mount(CameraId::kFront);
  slam::MonocularSlam slam(*cam, mount, params);
  // The landpad's centre on every frame where it is verified (as in the mission): scale pairs
  // against the pad's metric size. The drone's attitude at capture picks the conic's solution.
  PadDetectorParams det_params;
  det_params.pad_radius_m = a.pad_radius_m;
  if (auto err = det_params.validate(); !err.empty()) return fail(err);
  std::optional<PadDetector> detector;
  if (!a.no_landpad) detector.emplace(*cam, CameraId::kFront, det_params);
  int landpad_frames = 0;
  // The prior: navdata dead reckoning in odom, anchored at the known start (the origin).
  slam::NavdataOdometry prior;
  std::optional<NavdataMessage> newest_navdata;

  // World <- odom from the truth at the start: odom's origin is the start position on the floor
  // plane (z is the height above the floor), its yaw 0 the start heading.
  const bool have_truth = !rec.truth.empty();
  Eigen::Isometry3d T_world_odom = Eigen::Isometry3d::Identity();
  if (have_truth) {
    const auto& s0 = rec.truth.front().state;
    T_world_odom.linear() = Eigen::AngleAxisd(s0.attitude_rad.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T_world_odom.translation() = Eigen::Vector3d(s0.p_world_m.x(), s0.p_world_m.y(), 0.0);
  }

  std::ofstream traj;
  if (!a.trajectory.empty()) {
    traj.open(a.trajectory);
    if (!traj) return fail(fmt::format("{}: cannot write the trajectory", a.trajectory));
    traj << "# timestamp tx ty tz qx qy qz qw (s, m, " << (have_truth ? "world" : "odom")
         << " frame; alight slam " << a.recording << ")\n";
  }
  struct Row {
    TimeNs t;
    Eigen::Vector3d p_world_est, p_world_true, c_map, c_world_true;
    double scale;
  };
  std::vector<Row> rows;
  std::vector<double> tracking_ms;
  // Frame-to-frame body displacements (SlamOutput::displacement_odom_m, what the estimator
  // fuses) against the truth: their error per axis, and the error's share of the motion.
  double disp_err_sq = 0, disp_true_len = 0, disp_err_len = 0;
  int disp_n = 0;
  std::size_t frame_count = 0;
  const std::size_t total_frames =
      raw ? 0
          : static_cast<std::size_t>(
                std::count_if(rec.frames.begin(), rec.frames.end(),
                              [](const RecordedFrame& f) { return f.camera == CameraId::kFront; }));
  const bool progress = !a.json && !a.quiet;
  FrameStream stream;
  stream.on_navdata = [&](const NavdataMessage& m) {
    slam.add_navdata(m);
    prior.add(m);
    newest_navdata = m;
  };
  stream.on_frame = [&](const VideoFrame& f) -> Status {
    ++frame_count;
    std::optional<Eigen::Isometry3d> T_prior;
    if (auto s = prior.at(f.t_capture_ns)) T_prior = s->T_odom_body();
    const slam::SlamOutput o = slam.track(f, T_prior);
    if (detector) {
      DetectContext ctx;
      if (newest_navdata) ctx.attitude = newest_navdata->attitude_rad;  // the newest arrived by now
      const DetectResult d = detector->detect(f.image, ctx);
      if (!d.detections.empty()) {
        slam.add_landpad_observation(f.t_capture_ns, d.detections.front().center_cam_m);
        ++landpad_frames;
      }
    }
    const bool tracked = o.quality == slam::TrackingQuality::kGood || o.quality == slam::TrackingQuality::kWeak;
    if (tracked) {
      tracking_ms.push_back(o.tracking_ms);
      const Eigen::Isometry3d T_world_body = T_world_odom * o.T_odom_body;
      const Eigen::Vector3d p_true =
          have_truth ? truth_position(rec.truth, f.t_capture_ns) : Eigen::Vector3d::Zero();
      const Eigen::Vector3d c_true = have_truth
                                         ? truth_camera_centre(rec.truth, f.t_capture_ns, mount)
                                         : Eigen::Vector3d::Zero();
      rows.push_back({f.t_capture_ns, T_world_body.translation(), p_true, o.T_map_cam.translation(),
                      c_true, o.scale_m_per_unit});
      if (have_truth && o.metric && o.displacement_anchor && o.displacement_from_ns >= 0) {
        const Eigen::Vector3d d_true = p_true - truth_position(rec.truth, o.displacement_from_ns);
        const Eigen::Vector3d err = T_world_odom.linear() * o.displacement_odom_m - d_true;
        disp_err_sq += err.squaredNorm() / 3.0;
        disp_err_len += err.norm();
        disp_true_len += d_true.norm();
        ++disp_n;
      }
      if (traj) {
        const Eigen::Quaterniond q(T_world_body.linear());
        const Eigen::Vector3d& t = T_world_body.translation();
        traj << fmt::format("{:.6f} {:.5f} {:.5f} {:.5f} {:.6f} {:.6f} {:.6f} {:.6f}\n",
                            ns_to_s(f.t_capture_ns), t.x(), t.y(), t.z(), q.x(), q.y(), q.z(),
                            q.w());
      }
    }
    if (progress && frame_count % 100 == 0)
      fmt::print(stderr, "[{:6.2f} s] frame {}{}: {}, {} inliers, scale {:.3f} m/unit\n",
                 ns_to_s(f.t_capture_ns), frame_count,
                 total_frames > 0 ? fmt::format("/{}", total_frames) : std::string(),
                 slam::to_string(o.quality), o.inliers, o.scale_m_per_unit);
    return Ok{};
  };
  // What a real link does to the pictures: the simulated frames through the emulator's x264
  // (baseline, zero latency, one IDR per second) and libavcodec's decoder, in stream order.
  std::unique_ptr<ardrone::H264RoundTrip> codec;
  std::size_t h264_lost = 0;
  if (a.h264_kbps > 0) {
    if (raw) return fail("--h264: the raw recording's video is H.264 already");
    ardrone::H264EncoderParams ep;
    ep.width = cam->width;
    ep.height = cam->height;
    ep.bitrate_bps = a.h264_kbps * 1000;
    auto c = ardrone::H264RoundTrip::create(ep);
    if (!c) return fail("--h264: " + c.error());
    codec = std::move(*c);
    stream.on_frame = [&, process = stream.on_frame](const VideoFrame& f) -> Status {
      auto picture = codec->pass(f.image);
      if (!picture) return make_error("--h264: " + picture.error());
      if (picture->empty()) {  // zero latency gives one picture per frame; none: the frame is lost
        ++h264_lost;
        return Ok{};
      }
      VideoFrame g = f;
      g.image = std::move(*picture);
      return process(g);
    };
  }
  auto streamed = raw ? stream_flight_recording(a.recording, *cam, stream)
                      : stream_sim_recording(a.recording, rec, *cam, stream);
  if (!streamed) return fail(streamed.error());
  const std::size_t frames = streamed->frames;
  const slam::SlamStats& st = slam.stats();

  // Absolute trajectory error (no alignment but the known start) and the scale error after 3 s.
  std::optional<double> ate, scale_error, scale_error_max, scale_error_final, scale_error_global;
  int scale_error_frames = 0;
  if (have_truth && !rows.empty()) {
    double sq = 0;
    for (const auto& r : rows) sq += (r.p_world_est - r.p_world_true).squaredNorm();
    ate = std::sqrt(sq / static_cast<double>(rows.size()));
    // True metres per map unit: the similarity (Umeyama) between the camera centres in the map
    // and the true camera centres; the SLAM's own estimate is compared with its scale.
    Eigen::Matrix3Xd src(3, static_cast<Eigen::Index>(rows.size())), dst(3, static_cast<Eigen::Index>(rows.size()));
    for (std::size_t k = 0; k < rows.size(); ++k) {
      src.col(static_cast<Eigen::Index>(k)) = rows[k].c_map;
      dst.col(static_cast<Eigen::Index>(k)) = rows[k].c_world_true;
    }
    const Eigen::Matrix4d S = Eigen::umeyama(src, dst, true);
    const double lambda_true = std::cbrt(S.topLeftCorner<3, 3>().determinant());
    if (rows.size() >= 10 && lambda_true > 0) {
      std::vector<double> e;
      for (const auto& r : rows)
        if (ns_to_s(r.t) >= 3.0) e.push_back(std::abs(r.scale / lambda_true - 1.0));
      if (!e.empty()) {
        double sum = 0;
        for (double v : e) sum += v;
        scale_error_global = sum / static_cast<double>(e.size());
      }
    }
    // The map's scale drifts as it grows, so one true scale for the whole flight does not exist:
    // the true local scale at a frame is |true camera displacement| / |map displacement| over
    // the last local_window_s, where the camera moved at least local_min_move_m.
    constexpr double local_window_s = 1.0, local_min_move_m = 0.15;
    std::vector<double> e;
    std::size_t j = 0;
    for (std::size_t k = 0; k < rows.size(); ++k) {
      if (ns_to_s(rows[k].t) < 3.0) continue;
      while (j + 1 < k && ns_to_s(rows[j + 1].t) <= ns_to_s(rows[k].t) - local_window_s) ++j;
      if (ns_to_s(rows[k].t - rows[j].t) < local_window_s || ns_to_s(rows[k].t - rows[j].t) > 2 * local_window_s) continue;
      const double moved_true = (rows[k].c_world_true - rows[j].c_world_true).norm();
      const double moved_map = (rows[k].c_map - rows[j].c_map).norm();
      if (moved_true < local_min_move_m || moved_map <= 0) continue;
      e.push_back(std::abs(rows[k].scale / (moved_true / moved_map) - 1.0));
    }
    if (!e.empty()) {
      double sum = 0;
      for (double v : e) sum += v;
      scale_error = sum / static_cast<double>(e.size());
      scale_error_max = *std::max_element(e.begin(), e.end());
      scale_error_final = e.back();
      scale_error_frames = static_cast<int>(e.size());
    }
  }
  const double t_med = median(tracking_ms);
  if (a.json) {
    nlohmann::json j{
        {"frames", frames},
        {"ate_rmse_m", ate ? nlohmann::json(round_to(*ate, 5)) : nlohmann::json(nullptr)},
        {"scale_error",
         scale_error ? nlohmann::json(round_to(*scale_error, 5)) : nlohmann::json(nullptr)},
        {"scale_error_frames", scale_error_frames},
        {"scale_error_global", scale_error_global ? nlohmann::json(round_to(*scale_error_global, 5))
                                                  : nlohmann::json(nullptr)},
        {"displacement_error_rms_m",
         disp_n > 0 ? nlohmann::json(round_to(std::sqrt(disp_err_sq / disp_n), 5))
                    : nlohmann::json(nullptr)},
        {"displacement_error_rel", disp_true_len > 0
                                       ? nlohmann::json(round_to(disp_err_len / disp_true_len, 4))
                                       : nlohmann::json(nullptr)},
        {"first_view_anchored", st.first_view_anchored},
        {"tracking_ms_median", round_to(t_med, 3)},
        {"lost_frames", st.lost_frames},
        {"tracked_frames", rows.size()},
        {"landpad_frames", landpad_frames},
        {"landpad_pairs", st.landpad_pairs},
        {"premap_landpad_pairs", st.premap_landpad_pairs},
        {"keyframes", st.keyframes_created},
        {"relocalisations", st.relocalisations},
        {"mapping_ms_mean", round_to(st.ba_runs > 0 ? st.mapping_ms_total / st.ba_runs : 0.0, 3)}};
    fmt::print("{}\n", j.dump());
    return 0;
  }
  fmt::print("alight slam: {}\n", streamed->source);
  if (codec)
    fmt::print("alight slam: frames through x264 at {} kbit/s first ({} lost in decoding)\n",
               a.h264_kbps, h264_lost);
  fmt::print(
      "alight slam: {} forward frames, {} tracked, {} lost, {} relocalisations, {} "
      "initialisations\n",
      frames, rows.size(), st.lost_frames, st.relocalisations, st.initialisations);
  if (detector)
    fmt::print("landpad: verified in {} frames, {} scale pairs from it ({} from sightings before the map)\n",
               landpad_frames, st.landpad_pairs, st.premap_landpad_pairs);
  fmt::print("map: {} keyframes created ({} culled, {} left), {} points, {} bundle adjustments "
             "(mean {:.1f} ms, max {:.1f} ms, tracker waited {:.1f} ms in all)\n",
             st.keyframes_created, st.keyframes_culled, st.keyframes, st.map_points, st.ba_runs,
             st.ba_runs > 0 ? st.mapping_ms_total / st.ba_runs : 0.0, st.mapping_ms_max, st.mapping_wait_ms_total);
  fmt::print("tracking time per frame: median {:.2f} ms (target <= 10 ms)\n", t_med);
  fmt::print("scale: {:.4f} m per map unit, {} pairs ({} rejected)\n",
             rows.empty() ? 1.0 : rows.back().scale, st.scale_pairs, st.scale_pairs_rejected);
  if (ate) {
    fmt::print("absolute trajectory error (known start, no alignment): RMSE {:.1f} cm over {} frames, end {:.1f} cm\n",
               100 * *ate, rows.size(), 100 * (rows.back().p_world_est - rows.back().p_world_true).norm());
  } else {
    fmt::print("no ground truth in the recording: no trajectory error\n");
  }
  if (scale_error)
    fmt::print("scale error after 3 s (against the true local scale over 1 s of >= 15 cm of flight, {} frames): "
               "mean {:.2f} %, max {:.2f} %, final {:.2f} %\n",
               scale_error_frames, 100 * *scale_error, 100 * *scale_error_max, 100 * *scale_error_final);
  if (scale_error_global)
    fmt::print("scale error after 3 s against one scale for the whole flight: mean {:.2f} %\n", 100 * *scale_error_global);
  if (st.first_view_anchored) fmt::print("map re-anchored on the first view (moved {:.1f} cm)\n", 100 * st.anchor_shift_m);
  if (!a.trajectory.empty())
    fmt::print("trajectory (TUM format, {} frame) in {}\n", have_truth ? "world" : "odom",
               a.trajectory);
  return 0;
}

const CommandRegistrar kSlam{"45-slam", [](CLI::App& app, std::function<int()>* run) {
  auto a = std::make_shared<SlamArgs>();
  auto* cmd = app.add_subcommand("slam", "Monocular SLAM on a recording's forward frames: trajectory and scale error");
  cmd->add_option(
         "--recording", a->recording,
         "folder written by `alight sim --record` or `alight land --record`, or a raw AR.Drone 2.0 "
         "recording of `alight ardrone record` (decoded as it is read)")
      ->required();
  cmd->add_option("--calib", a->calib, "forward camera_info YAML (default: the shipped calibration)");
  cmd->add_option("--trajectory", a->trajectory, "write the poses here (TUM: t tx ty tz qx qy qz qw, world frame)");
  cmd->add_flag("--json", a->json,
                "print {\"frames\", \"ate_rmse_m\", \"scale_error\", \"tracking_ms_median\", \"lost_frames\", ...}");
  cmd->add_flag("--synchronous", a->synchronous, "run the mapping on the tracking thread (same results)");
  cmd->add_flag("-q,--quiet", a->quiet, "no progress output");
  cmd->add_flag("--debug", a->debug, "one line per frame and per bundle adjustment on stderr");
  cmd->add_option("--scale-tau", a->scale_tau_s, "scale estimator: recency time constant, s (0: one scale for all pairs)");
  cmd->add_option("--scale-horizontal-weight", a->scale_horizontal_weight,
                  "scale estimator: weight of the flow-based horizontal displacements (0..1)");
  cmd->add_flag("--no-anchor", a->no_anchor, "do not re-anchor the map on the first view");
  cmd->add_flag("--no-landpad", a->no_landpad,
                "do not detect the landpad (its metric size gives scale pairs, as in the mission)");
  cmd->add_option("--pad-radius", a->pad_radius_m, "the landpad's outer radius, m")
      ->check(CLI::Range(1e-3, 10.0));
  cmd->add_option("--h264", a->h264_kbps,
                  "a simulated recording's frames through x264 at this bitrate (kbit/s) first, as "
                  "a real link "
                  "delivers them (the emulator streams 1500)")
      ->check(CLI::Range(1, 100000));
  cmd->add_flag("--integrate", a->integrate, "odometry-style output once the scale is metric (SlamParams::integrate_output)");
  cmd->callback([run, a] { *run = [a] { return run_slam(*a); }; });
}};

}  // namespace
}  // namespace alight::cli
