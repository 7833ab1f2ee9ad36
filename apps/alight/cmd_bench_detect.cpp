// `alight bench detect`: the paper's Table 1 on this machine. Median milliseconds per stage of
// the landpad pipeline over rendered, cluttered 640x360 forward-camera frames with the pad in
// view, single thread, in both rectification modes; OpenCV's EdgeDrawing ellipse detector on the
// same frames. All frames are rendered first; only detection is timed.
#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <nlohmann/json.hpp>
#include <opencv2/core/utility.hpp>

#include "alight/perception/eval.h"
#include "alight/render/renderer.h"
#include "cli_util.h"
#include "command.h"

namespace alight::cli {
namespace {

struct BenchArgs {
  int frames = 200;
  int repeat = 3;
  double min_b = 8.0, max_view = 80.0;  // frames in the recall target's domain
  std::uint64_t seed = 2024;
  bool json = false;
};

struct Frame {
  cv::Mat image;
  render::PadTruth truth;
  EulerRpy attitude;
};

struct ModeResult {
  double rectify = 0, ellipses = 0, match = 0, pose = 0, total = 0;  // medians, ms
  int detected = 0;
  double distance_rel_median = 0;
  double total_cpu = 0;  // median thread CPU time of detect(), ms
  // Ellipse sub-stages (EllipseStats), medians of the fastest run per frame, ms; fits per frame.
  double edges = 0, link = 0, lines = 0, curves = 0, group = 0, refine = 0, fits = 0;
  // The cascade's worst case: frames where the first pass verified no landpad, so the ellipse
  // detector's second pass ran and its ellipses were matched too; median total ms (NaN if none).
  int second_pass_frames = 0;
  double second_pass_total = 0;
};

double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}

// Each frame is detected `repeat` times; per stage the fastest run counts (the machine may be
// shared: the minimum is the least disturbed measurement), then the median over the frames.
ModeResult run_mode(const std::vector<Frame>& frames, const CameraInfo& cam, RectifyMode mode,
                    int repeat) {
  PadDetectorParams params;
  params.rectify_mode = mode;
  PadDetector det(cam, CameraId::kFront, params);
  DetectContext ctx;
  for (std::size_t i = 0; i < std::min<std::size_t>(5, frames.size()); ++i)
    det.detect(frames[i].image, ctx);  // warm up
  std::vector<double> r, e, m, p, t, cpu, dist;
  std::vector<double> se, sl, sd, sc, sg, sr, sf, t2;
  ModeResult out;
  for (const Frame& f : frames) {
    ctx.attitude = f.attitude;
    DetectResult res;
    DetectTiming best;
    EllipseStats best_st;
    double best_cpu = 0;
    for (int k = 0; k < repeat; ++k) {
      const double c0 = thread_cpu_ms();
      res = det.detect(f.image, ctx);
      const double c = thread_cpu_ms() - c0;
      const DetectTiming& tm = res.timing;
      const EllipseStats& es = res.ellipse_stats;
      if (k == 0) {
        best = tm;
        best_st = es;
        best_cpu = c;
        continue;
      }
      best_st.edges_ms = std::min(best_st.edges_ms, es.edges_ms);
      best_st.link_ms = std::min(best_st.link_ms, es.link_ms);
      best_st.lines_ms = std::min(best_st.lines_ms, es.lines_ms);
      best_st.curves_ms = std::min(best_st.curves_ms, es.curves_ms);
      best_st.group_ms = std::min(best_st.group_ms, es.group_ms);
      best_st.refine_ms = std::min(best_st.refine_ms, es.refine_ms);
      best.rectify_ms = std::min(best.rectify_ms, tm.rectify_ms);
      best.ellipses_ms = std::min(best.ellipses_ms, tm.ellipses_ms);
      best.match_ms = std::min(best.match_ms, tm.match_ms);
      best.pose_ms = std::min(best.pose_ms, tm.pose_ms);
      best.total_ms = std::min(best.total_ms, tm.total_ms);
      best_cpu = std::min(best_cpu, c);
    }
    r.push_back(best.rectify_ms);
    e.push_back(best.ellipses_ms);
    m.push_back(best.match_ms);
    p.push_back(best.pose_ms);
    t.push_back(best.total_ms);
    if (res.second_pass) t2.push_back(best.total_ms);
    cpu.push_back(best_cpu);
    se.push_back(best_st.edges_ms);
    sl.push_back(best_st.link_ms);
    sd.push_back(best_st.lines_ms);
    sc.push_back(best_st.curves_ms);
    sg.push_back(best_st.group_ms);
    sr.push_back(best_st.refine_ms);
    sf.push_back(best_st.fits);
    std::vector<EllipseGeometry> dets;
    for (const auto& d : res.detections) dets.push_back(d.ellipse_px);
    const EllipseGeometry te{f.truth.ellipse.cx, f.truth.ellipse.cy, f.truth.ellipse.a,
                             f.truth.ellipse.b, deg2rad(f.truth.ellipse.theta_deg)};
    const eval::Association a = eval::associate(te, dets);
    if (a.matched >= 0) {
      ++out.detected;
      dist.push_back(eval::pose_errors(res.detections[a.matched], f.truth).distance_rel);
    }
  }
  out.rectify = eval::quantile(r, 0.5);
  out.ellipses = eval::quantile(e, 0.5);
  out.match = eval::quantile(m, 0.5);
  out.pose = eval::quantile(p, 0.5);
  out.total = eval::quantile(t, 0.5);
  out.second_pass_frames = static_cast<int>(t2.size());
  out.second_pass_total = eval::quantile(t2, 0.5);
  out.total_cpu = eval::quantile(cpu, 0.5);
  out.edges = eval::quantile(se, 0.5);
  out.link = eval::quantile(sl, 0.5);
  out.lines = eval::quantile(sd, 0.5);
  out.curves = eval::quantile(sc, 0.5);
  out.group = eval::quantile(sg, 0.5);
  out.refine = eval::quantile(sr, 0.5);
  out.fits = eval::quantile(sf, 0.5);
  out.distance_rel_median = eval::quantile(dist, 0.5);
  return out;
}

nlohmann::json stages_json(const ModeResult& m) {
  return {{"rectify", round_to(m.rectify, 4)},
          {"ellipses", round_to(m.ellipses, 4)},
          {"match", round_to(m.match, 4)},
          {"pose", round_to(m.pose, 4)},
          {"total", round_to(m.total, 4)}};
}

int run_bench(const BenchArgs& a) {
  if (a.frames < 1) return fail("--frames must be at least 1");
  auto scene = render::load_scene(render::default_scene_path("cluttered"));
  if (!scene) return fail(scene.error());
  auto front = load_camera_info(default_calibration_path(CameraId::kFront));
  if (!front) return fail(front.error());
  auto bottom = load_camera_info(default_calibration_path(CameraId::kBottom));
  if (!bottom) return fail(bottom.error());
  if (front->width != 640 || front->height != 360)
    return fail(fmt::format("the front calibration is {}x{}, the benchmark expects 640x360",
                            front->width, front->height));
  eval::SweepParams sp;  // distance 0.5-5 m, tilt, degradations: as the evaluation sweep
  std::string error;
  auto world = eval::make_world(std::move(*scene), *front, *bottom, sp, &error);
  if (!world) return fail(error);
  cv::setNumThreads(0);  // single thread, also inside OpenCV

  // 1. Render everything first.
  std::vector<Frame> frames;
  {
    render::Renderer renderer(world->with_pad, world->front);
    cv::Mat clean;
    for (int i = 0; static_cast<int>(frames.size()) < a.frames && i < 20 * a.frames; ++i) {
      auto v = eval::sample_view(*world, sp, a.seed, i, eval::FrameKind::kPad, CameraId::kFront);
      if (!v) continue;
      const Eigen::Isometry3d T = eval::camera_pose(*v);
      Frame f;
      f.truth = render::pad_truth(world->with_pad, world->front, T, CameraId::kFront);
      if (f.truth.minor_px < a.min_b || f.truth.viewing_angle_deg > a.max_view) continue;
      renderer.render(T, clean);
      render::degrade(clean, f.image, v->degradation);
      f.attitude = v->attitude_measured;
      frames.push_back(std::move(f));
      if (!a.json) std::fprintf(stderr, "\rrendering %zu/%d", frames.size(), a.frames);
    }
    if (!a.json) std::fprintf(stderr, "\n");
  }
  if (frames.empty()) return fail("no frame could be placed");

  // 2. Time the pipeline in both rectification modes, then EdgeDrawing.
  const int repeat = std::max(1, a.repeat);
  const ModeResult edge = run_mode(frames, *front, RectifyMode::kEdgePoints, repeat);
  const ModeResult whole = run_mode(frames, *front, RectifyMode::kWholeImage, repeat);
  std::vector<cv::Mat> images;
  for (const Frame& f : frames) images.push_back(f.image);
  std::size_t ed_ellipses = 0;
  std::vector<double> ed_ms = eval::time_edge_drawing(images, &ed_ellipses);
  for (int k = 1; k < repeat; ++k) {
    const std::vector<double> again = eval::time_edge_drawing(images);
    for (std::size_t i = 0; i < ed_ms.size(); ++i) ed_ms[i] = std::min(ed_ms[i], again[i]);
  }
  const double ed_median = eval::quantile(ed_ms, 0.5);
  const int n = static_cast<int>(frames.size());
  const bool edge_faster = edge.total <= whole.total;
  constexpr double kPaperTotal = 47.24, kPaperEllipses = 24.70, kPaperRectify = 11.20,
                   kPaperMatch = 11.33;

  if (a.json) {
    nlohmann::json j;
    j["frames"] = n;
    j["rectify_mode"] = "edge_points";
    j["repeat"] = repeat;
    j["min_b_px"] = a.min_b;
    j["max_view_deg"] = a.max_view;
    j["median_ms"] = stages_json(edge);
    j["total_cpu_ms"] = round_to(edge.total_cpu, 4);
    j["second_pass_frames"] = edge.second_pass_frames;
    j["second_pass_total_ms"] = std::isfinite(edge.second_pass_total)
                                    ? nlohmann::json(round_to(edge.second_pass_total, 4))
                                    : nlohmann::json(nullptr);
    j["ellipse_stages_ms"] = {{"edges", round_to(edge.edges, 4)},   {"link", round_to(edge.link, 4)},
                              {"lines", round_to(edge.lines, 4)},   {"curves", round_to(edge.curves, 4)},
                              {"group", round_to(edge.group, 4)},   {"refine", round_to(edge.refine, 4)}};
    j["ellipse_fits_per_frame"] = edge.fits;
    j["detection_rate"] = round_to(static_cast<double>(edge.detected) / n, 4);
    j["distance_error_rel_median"] = std::isfinite(edge.distance_rel_median)
                                         ? nlohmann::json(round_to(edge.distance_rel_median, 5))
                                         : nlohmann::json(nullptr);
    j["edgedrawing_ms"] = round_to(ed_median, 4);
    j["edgedrawing_over_ellipses"] = round_to(ed_median / edge.ellipses, 3);
    j["edgedrawing_ellipses_per_frame"] = round_to(static_cast<double>(ed_ellipses) / n, 2);
    j["whole_image"] = {
        {"median_ms", stages_json(whole)},
        {"detection_rate", round_to(static_cast<double>(whole.detected) / n, 4)},
        {"distance_error_rel_median", std::isfinite(whole.distance_rel_median)
                                          ? nlohmann::json(round_to(whole.distance_rel_median, 5))
                                          : nlohmann::json(nullptr)},
        {"edgedrawing_over_ellipses", round_to(ed_median / whole.ellipses, 3)}};
    j["faster_mode"] = edge_faster ? "edge_points" : "whole_image";
    j["paper_ms"] = {{"rectify", kPaperRectify},
                     {"ellipses", kPaperEllipses},
                     {"match", kPaperMatch},
                     {"total", kPaperTotal}};
    fmt::print("{}\n", j.dump());
    return 0;
  }
  fmt::print(
      "alight bench detect: {} rendered cluttered 640x360 forward-camera frames (pad in view, "
      "b >= {} px, view <= {} deg, degraded), one thread; median over the frames of the fastest of "
      "{} runs, "
      "ms\n\n",
      n, a.min_b, a.max_view, repeat);
  fmt::print("{:<14} {:>12} {:>12} {:>10}\n", "stage", "edge points", "whole image", "paper");
  auto row = [](const char* name, double x, double y, double paper) {
    fmt::print("{:<14} {:>12.3f} {:>12.3f} {:>10}\n", name, x, y,
               paper > 0 ? fmt::format("{:.2f}", paper) : "-");
  };
  row("rectify", edge.rectify, whole.rectify, kPaperRectify);
  row("ellipses", edge.ellipses, whole.ellipses, kPaperEllipses);
  row("match", edge.match, whole.match, kPaperMatch);
  row("pose", edge.pose, whole.pose, 0);
  row("total", edge.total, whole.total, kPaperTotal);
  row("total (CPU)", edge.total_cpu, whole.total_cpu, 0);
  auto second = [](const ModeResult& m) {
    return std::isfinite(m.second_pass_total)
               ? fmt::format("{:.3f} ({})", m.second_pass_total, m.second_pass_frames)
               : std::string("- (0)");
  };
  fmt::print("{:<14} {:>12} {:>12} {:>10}   (frames where the first pass verified no pad)\n",
             "total 2nd pass", second(edge), second(whole), "-");
  fmt::print("\n{:<14} {:>12} {:>12}\n", "", "edge points", "whole image");
  fmt::print("{:<14} {:>12} {:>12}\n", "detected", fmt::format("{}/{}", edge.detected, n),
             fmt::format("{}/{}", whole.detected, n));
  auto p = [](double v) {
    return std::isfinite(v) ? fmt::format("{:.3f}%", 100 * v) : std::string("-");
  };
  fmt::print("{:<14} {:>12} {:>12}\n", "dist err med", p(edge.distance_rel_median),
             p(whole.distance_rel_median));
  fmt::print("\nfaster: {} ({:.3f} vs {:.3f} ms total); equally accurate on these frames: {}\n",
             edge_faster ? "edge points" : "whole image", edge_faster ? edge.total : whole.total,
             edge_faster ? whole.total : edge.total,
             edge.detected == whole.detected ? "same detection count" : "detection counts differ");
  fmt::print(
      "EdgeDrawing (detectEdges + detectEllipses, raw frame): {:.3f} ms, {:.1f} ellipses per "
      "frame; "
      "EdgeDrawing / our ellipse stage = {:.2f} (edge points), {:.2f} (whole image)\n",
      ed_median, static_cast<double>(ed_ellipses) / n, ed_median / edge.ellipses,
      ed_median / whole.ellipses);
  fmt::print("targets: total <= 3 ms [{}], ellipse stage faster than EdgeDrawing [{}]\n",
             edge.total <= 3.0 ? "pass" : "FAIL", edge.ellipses < ed_median ? "pass" : "FAIL");
  return 0;
}

const CommandRegistrar kRegistrar{
    "61-bench-detect", [](CLI::App& app, std::function<int()>* run) {
      auto a = std::make_shared<BenchArgs>();
      auto* parent = group_command(app, "bench", "Benchmarks that print figures");
      auto* cmd = parent->add_subcommand(
          "detect", "The paper's Table 1: median ms per pipeline stage, and EdgeDrawing");
      cmd->add_option("--frames", a->frames, "Number of rendered frames")->capture_default_str();
      cmd->add_option("--min-b", a->min_b, "Smallest minor semi-axis of the pad in the frames, px")
          ->capture_default_str();
      cmd->add_option("--max-view", a->max_view,
                      "Largest viewing angle of the pad in the frames, deg")
          ->capture_default_str();
      cmd->add_option("--repeat", a->repeat, "Runs per frame (the fastest counts)")
          ->capture_default_str();
      cmd->add_option("--seed", a->seed, "Seed of the rendered views")->capture_default_str();
      cmd->add_flag("--json", a->json, "One JSON object");
      cmd->callback([run, a] { *run = [a] { return run_bench(*a); }; });
    }};

}  // namespace
}  // namespace alight::cli
