// `alight eval detect`: the landpad pipeline on a deterministic sweep of rendered views (issue 2,
// "What it must reach"): recall, false detections, pose errors by minor semi-axis and viewing
// angle, with the targets marked pass / fail.
#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/core/utility.hpp>

#include "alight/perception/eval.h"
#include "cli_util.h"
#include "command.h"

namespace alight::cli {
namespace {

struct EvalArgs {
  int n = 1500;
  std::uint64_t seed = 1;
  bool json = false, whole_image = false, no_degrade = false, diagnose_small = false,
       lighting = false;
  std::string scene = "cluttered", dump, frames_out;
  int threads = 2;
};

nlohmann::json num(double v, int decimals) {
  return std::isfinite(v) ? nlohmann::json(round_to(v, decimals)) : nlohmann::json(nullptr);
}

nlohmann::json bin_json(const eval::Bin& b) {
  return {{"bin", b.label},
          {"lo", b.lo},
          {"hi", std::isfinite(b.hi) ? nlohmann::json(b.hi) : nlohmann::json(nullptr)},
          {"frames", b.frames},
          {"detected", b.detected},
          {"recall", num(b.recall, 4)},
          {"distance_error_rel_median", num(b.distance_rel_median, 5)},
          {"distance_error_rel_p95", num(b.distance_rel_p95, 5)},
          {"normal_error_deg_median", num(b.normal_deg_median, 3)},
          {"normal_error_deg_p95", num(b.normal_deg_p95, 3)},
          {"yaw_error_deg_median", num(b.yaw_deg_median, 3)},
          {"yaw_error_deg_p95", num(b.yaw_deg_p95, 3)}};
}

nlohmann::json summary_json(const eval::Summary& s, const EvalArgs& a) {
  nlohmann::json j;
  j["frames"] = s.frames;
  j["seed"] = a.seed;
  j["scene"] = a.scene;
  j["lighting"] = a.lighting;
  j["positive_frames"] = s.positive_frames;
  j["negative_frames"] = s.negative_frames;
  j["away_frames"] = s.away_frames;
  j["distractor_only_frames"] = s.distractor_frames;
  j["skipped_frames"] = s.skipped;
  j["detected"] = s.detected;
  j["recall"] = num(s.recall, 4);
  j["recall_b_ge_8"] = num(s.recall_b_ge_8, 4);
  j["frames_b_ge_8"] = s.frames_b_ge_8;
  j["recall_b_5_8"] = num(s.recall_b_5_8, 4);
  j["frames_b_5_8"] = s.frames_b_5_8;
  j["false_positives"] = s.false_positives;
  j["false_positives_per_frame"] = num(s.false_positives_per_frame, 5);
  j["false_positive_frames"] = s.false_frames;
  j["false_positive_frames_rate"] = num(s.false_positive_frames_rate, 5);
  j["false_positive_frames_with_pad"] = s.false_frames_positive;
  j["false_positive_frames_without_pad"] = s.false_frames_negative;
  j["duplicates"] = s.duplicates;
  j["distance_error_rel_median"] = num(s.distance_rel_median, 5);
  j["distance_error_rel_p95"] = num(s.distance_rel_p95, 5);
  j["normal_error_deg_median"] = num(s.normal_deg_median, 3);
  j["normal_error_deg_p95"] = num(s.normal_deg_p95, 3);
  j["domain_distance_error_rel_median"] = num(s.domain_distance_rel_median, 5);
  j["domain_distance_error_rel_p95"] = num(s.domain_distance_rel_p95, 5);
  j["domain_normal_error_deg_median"] = num(s.domain_normal_deg_median, 3);
  j["domain_normal_error_deg_p95"] = num(s.domain_normal_deg_p95, 3);
  j["yaw_error_deg_median"] = num(s.yaw_deg_median, 3);
  j["yaw_error_deg_p95"] = num(s.yaw_deg_p95, 3);
  j["yaw_samples"] = s.yaw_samples;
  j["normal_error_above_10deg"] = s.wrong_normal;
  j["matched_from_inner_edge"] = s.inner_edge;
  nlohmann::json causes = nlohmann::json::object();
  for (const auto& [k, n] : s.miss_causes) causes[k] = n;
  j["miss_causes"] = causes;
  j["no_ellipse_true_ring_verified"] = s.no_ellipse_true_ring_verified;
  j["no_ellipse_true_ring_verified_b_5_8"] = s.no_ellipse_true_ring_verified_b_5_8;
  j["by_minor_axis"] = nlohmann::json::array();
  for (const auto& b : s.by_minor_axis) j["by_minor_axis"].push_back(bin_json(b));
  j["by_view_angle"] = nlohmann::json::array();
  for (const auto& b : s.by_view_angle) j["by_view_angle"].push_back(bin_json(b));
  j["targets"] = nlohmann::json::array();
  for (const auto& t : s.targets)
    j["targets"].push_back({{"name", t.name},
                            {"key", t.key},
                            {"value", num(t.value, 5)},
                            {"limit", t.limit},
                            {"at_least", t.at_least},
                            {"samples", t.samples},
                            {"pass", t.pass()}});
  j["total_ms_median"] = num(s.total_ms_median, 3);
  j["total_ms_p95"] = num(s.total_ms_p95, 3);
  return j;
}

std::string pct(double v) {
  return std::isfinite(v) ? fmt::format("{:6.2f}%", 100 * v) : "     - ";
}
std::string deg(double v) { return std::isfinite(v) ? fmt::format("{:6.2f}", v) : "     -"; }

void print_bins(const char* title, const std::vector<eval::Bin>& bins) {
  fmt::print("\n{:<10} {:>6} {:>8}  {:>8} {:>8}  {:>7} {:>7}  {:>7} {:>7}\n", title, "frames",
             "recall", "dist med", "dist p95", "nrm med", "nrm p95", "yaw med", "yaw p95");
  for (const auto& b : bins)
    fmt::print("{:<10} {:>6} {:>8}  {:>8} {:>8}  {:>7} {:>7}  {:>7} {:>7}\n", b.label, b.frames,
               b.frames ? fmt::format("{:.4f}", b.recall) : "-", pct(b.distance_rel_median),
               pct(b.distance_rel_p95), deg(b.normal_deg_median), deg(b.normal_deg_p95),
               deg(b.yaw_deg_median), deg(b.yaw_deg_p95));
}

void print_summary(const eval::Summary& s, const EvalArgs& a, double seconds, bool enlarged) {
  fmt::print("alight eval detect: {} frames (seed {}, scene {}{}{}), {:.1f} s\n", s.frames, a.seed,
             a.scene, enlarged ? ", room enlarged to fit 5 m" : "",
             a.lighting ? ", uneven light" : "", seconds);
  fmt::print(
      "  positive {} | negative {} (pad out of view {}, pad removed / distractors {}) | skipped "
      "{}\n",
      s.positive_frames, s.negative_frames, s.away_frames, s.distractor_frames, s.skipped);
  fmt::print(
      "  recall {:.4f} ({} / {}); b >= 8 & view <= 80: {:.4f} of {}; 5 <= b < 8 & view <= 80: "
      "{:.4f} of {}\n",
      s.recall, s.detected, s.positive_frames, s.recall_b_ge_8, s.frames_b_ge_8, s.recall_b_5_8,
      s.frames_b_5_8);
  fmt::print(
      "  false detections: {} ({:.4f} per frame), frames with any: {} = {} (with pad {}, without "
      "{}); "
      "duplicates {}\n",
      s.false_positives, s.false_positives_per_frame, s.false_frames,
      pct(s.false_positive_frames_rate), s.false_frames_positive, s.false_frames_negative,
      s.duplicates);
  fmt::print(
      "  pose, all matched: distance error median {} p95 {}, normal error median {} p95 {} deg\n",
      pct(s.distance_rel_median), pct(s.distance_rel_p95), deg(s.normal_deg_median),
      deg(s.normal_deg_p95));
  fmt::print(
      "  pose, b >= 8 & view <= 80: distance error median {} p95 {}, normal error median {} p95 {} "
      "deg\n",
      pct(s.domain_distance_rel_median), pct(s.domain_distance_rel_p95),
      deg(s.domain_normal_deg_median), deg(s.domain_normal_deg_p95));
  fmt::print(
      "  yaw error (mod 180, b > 15 px, {} frames): median {} p95 {} deg; normal error > 10 deg: "
      "{}; "
      "matched on the inner edge: {}\n",
      s.yaw_samples, deg(s.yaw_deg_median), deg(s.yaw_deg_p95), s.wrong_normal, s.inner_edge);
  std::string causes;
  for (const auto& [k, n] : s.miss_causes) causes += fmt::format(" {} {},", k, n);
  if (!causes.empty()) causes.pop_back();
  fmt::print("  misses by stage:{}\n", causes.empty() ? " none" : causes);
  fmt::print(
      "  no_ellipse misses the matcher verifies on the true ring ellipse: {} (5 <= b < 8 & view "
      "<= 80: {})\n",
      s.no_ellipse_true_ring_verified, s.no_ellipse_true_ring_verified_b_5_8);
  fmt::print(
      "  detector time per frame: median {:.2f} ms, p95 {:.2f} ms (2 threads share the cores)\n",
      s.total_ms_median, s.total_ms_p95);
  print_bins("b [px]", s.by_minor_axis);
  print_bins("view [deg]", s.by_view_angle);
  fmt::print("\nTargets (issue 2):\n");
  for (const auto& t : s.targets) {
    const bool pc = t.key.find("rate") != std::string::npos ||
                    t.key.find("recall") != std::string::npos ||
                    t.key.find("rel") != std::string::npos;
    const std::string v = pc ? pct(t.value) : deg(t.value), l = pc ? pct(t.limit) : deg(t.limit);
    fmt::print("  [{}] {:<48} {} {} {}  (n = {})\n",
               t.samples == 0 ? "n/a "
               : t.pass()     ? "pass"
                              : "FAIL",
               t.name, v, t.at_least ? ">=" : "<=", l, t.samples);
  }
}

int run_eval(const EvalArgs& a) {
  if (a.n < 1) return fail("--n must be at least 1");
  if (a.threads < 1) return fail("--threads must be at least 1");
  const std::string scene_path =
      (a.scene == "room" || a.scene == "cluttered") ? render::default_scene_path(a.scene) : a.scene;
  auto scene = render::load_scene(scene_path);
  if (!scene) return fail(scene.error());
  if (!scene->pad) return fail(fmt::format("{}: the scene has no landpad", scene_path));
  auto front = load_camera_info(default_calibration_path(CameraId::kFront));
  if (!front) return fail(front.error());
  auto bottom = load_camera_info(default_calibration_path(CameraId::kBottom));
  if (!bottom) return fail(bottom.error());
  eval::SweepConfig cfg;
  cfg.frames = a.n;
  cfg.seed = a.seed;
  cfg.threads = a.threads;
  cfg.params.degrade = !a.no_degrade;
  cfg.params.lighting = a.lighting;
  if (a.whole_image) cfg.detector.rectify_mode = RectifyMode::kWholeImage;
  cfg.diagnose_small = a.diagnose_small;
  if (!a.dump.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(a.dump, ec);
    if (ec) return fail(fmt::format("{}: cannot create the dump folder: {}", a.dump, ec.message()));
    cfg.dump_dir = a.dump;
  }
  std::string error;
  auto world = eval::make_world(std::move(*scene), *front, *bottom, cfg.params, &error);
  if (!world) return fail(error);
  cv::setNumThreads(0);  // our own threads; OpenCV's would only compete for the same cores
  int last_shown = -1;
  cfg.progress = [&](int done, int total) {
    const int pc = 100 * done / total;
    if (pc == last_shown && done != total) return;
    last_shown = pc;
    const int w = 40, fill = w * done / total;
    std::fprintf(stderr, "\r[%s%s] %d/%d", std::string(fill, '#').c_str(),
                 std::string(w - fill, ' ').c_str(), done, total);
    if (done == total) std::fprintf(stderr, "\n");
    std::fflush(stderr);
  };
  const auto t0 = std::chrono::steady_clock::now();
  const auto frames = eval::run_sweep(*world, cfg);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const eval::Summary s = eval::summarize(frames);
  if (!a.frames_out.empty()) {
    std::FILE* f = std::fopen(a.frames_out.c_str(), "w");
    if (!f) return fail(fmt::format("{}: cannot write", a.frames_out));
    for (const auto& r : frames) {
      nlohmann::json j = {{"index", r.view.index},
                          {"kind", eval::to_string(r.view.kind)},
                          {"camera", to_string(r.view.camera)},
                          {"rendered", r.rendered},
                          {"pad_visible", r.pad_visible},
                          {"b", round_to(r.minor_px, 3)},
                          {"a", round_to(r.major_px, 3)},
                          {"cx", round_to(r.center_x_px, 2)},
                          {"cy", round_to(r.center_y_px, 2)},
                          {"view_deg", round_to(r.view_angle_deg, 2)},
                          {"distance_m", round_to(r.distance_m, 4)},
                          {"ellipses", r.ellipses},
                          {"detections", r.detections},
                          {"detected", r.detected},
                          {"false_positives", r.false_positives},
                          {"duplicates", r.duplicates},
                          {"miss", eval::to_string(r.miss)},
                          {"miss_ellipse_rank", r.miss_ellipse_rank},
                          {"miss_match_score", round_to(r.miss_match_score, 4)},
                          {"miss_true_ring_score", round_to(r.miss_true_ring_score, 4)},
                          {"miss_true_ring_verified", r.miss_true_ring_verified},
                          {"total_ms", round_to(r.timing.total_ms, 3)},
                          {"blur_px", round_to(r.view.degradation.blur_length_px, 2)},
                          {"noise_sigma", round_to(r.view.degradation.noise_sigma, 2)},
                          {"jpeg_quality", r.view.degradation.jpeg_quality}};
      if (r.detected)
        j["errors"] = {{"distance_rel", round_to(r.errors.distance_rel, 6)},
                       {"normal_deg", round_to(r.errors.normal_deg, 4)},
                       {"yaw_deg", round_to(r.errors.yaw_deg, 4)},
                       {"inner_edge", r.from_inner_edge}};
      std::fprintf(f, "%s\n", j.dump().c_str());
    }
    std::fclose(f);
  }
  if (a.json) {
    nlohmann::json j = summary_json(s, a);
    j["seconds"] = round_to(seconds, 2);
    j["room_enlarged"] = world->room_enlarged;
    fmt::print("{}\n", j.dump());
  } else {
    print_summary(s, a, seconds, world->room_enlarged);
  }
  return 0;
}

const CommandRegistrar kRegistrar{
    "60-eval-detect", [](CLI::App& app, std::function<int()>* run) {
      auto a = std::make_shared<EvalArgs>();
      auto* parent =
          group_command(app, "eval", "Evaluations that print figures (detection, landing)");
      auto* cmd = parent->add_subcommand("detect",
                                         "Recall, false detections and pose errors of the landpad "
                                         "detector on a sweep of rendered views");
      cmd->add_option("--n", a->n, "Number of frames")->capture_default_str();
      cmd->add_option("--seed", a->seed, "Seed of the sweep (same seed, same figures)")
          ->capture_default_str();
      cmd->add_option("--scene", a->scene, "room, cluttered or a scene YAML file")
          ->capture_default_str();
      cmd->add_option("--threads", a->threads, "Worker threads (one renderer and detector each)")
          ->capture_default_str();
      cmd->add_option("--dump", a->dump,
                      "Write missed and false frames (truth dashed yellow, detections) here");
      cmd->add_flag("--json", a->json, "One JSON object with all figures");
      cmd->add_option("--frames-out", a->frames_out, "Write one JSON line per frame to this file");
      cmd->add_flag("--diagnose-small", a->diagnose_small,
                    "For each missed 5-8 px pad without its ellipse, one line on stderr: found by "
                    "step 7 with clusters, more regions, or on the true region?");
      cmd->add_flag("--whole-image", a->whole_image,
                    "Detector rectifies the whole image (RectifyMode::kWholeImage)");
      cmd->add_flag(
          "--lighting", a->lighting,
          "uneven light too: a falloff across the frame and a shadow's edge across the pad");
      cmd->add_flag("--no-degrade", a->no_degrade,
                    "Clean renders (no blur, exposure, noise, JPEG)");
      cmd->callback([run, a] { *run = [a] { return run_eval(*a); }; });
    }};

}  // namespace
}  // namespace alight::cli
