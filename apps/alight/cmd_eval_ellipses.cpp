// `alight eval ellipses [--truth FILE] [--repeat N] [--overlay DIR] [--detections] [--json]`:
// the bare ellipse detector beside OpenCV's EdgeDrawing on photographs with hand-labelled
// ellipses (photo_eval.h has the protocol): true and false detections of each, time per image,
// and the ratios.
#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "alight/core/stats.h"
#include "alight/ellipse/detector.h"
#include "alight/perception/photo_eval.h"
#include "command.h"

namespace alight::cli {
namespace {

struct EvalEllipsesOptions {
  std::string truth = std::string(ALIGHT_DATA_DIR) + "/photos/opencv_samples.yaml";
  std::string source_dir;  // overrides the truth file's
  int repeat = 5;
  double max_residual = EllipseParams{}.max_residual;  // the paper's rho (0.075)
  bool paper_validation = false;  // without the two photograph checks (detector.h)
  bool loose_completion = false;  // the loose completion round in the first pass too
  int synthetic = 0;              // > 0: this many synthetic occlusion scenes instead of photos
  unsigned seed = 1000;           // first synthetic scene
  std::string overlay_dir;
  bool detections = false;
  bool json = false;
  std::string draft;  // write a truth draft: the union of both detectors' ellipses
};

using Clock = std::chrono::steady_clock;

struct Run {
  std::vector<Ellipse> found;
  std::vector<int> match;  // per detection: truth index or -1
  eval::MatchCount count;
  double ms = 0;  // median over the repeats
};

template <typename Detect>
Run run_detector(const cv::Mat& gray, const eval::PhotoTruth& truth, double min_iou, int repeat,
                 Detect&& detect) {
  Run r;
  r.found = detect(gray);  // untimed: warms caches and buffers
  std::vector<double> ms;
  for (int i = 0; i < repeat; ++i) {
    const auto t0 = Clock::now();
    r.found = detect(gray);
    ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
  }
  r.ms = median(ms);
  r.count = eval::match_ellipses(truth.ellipses, r.found, min_iou, &r.match, truth.ignore);
  return r;
}

void draw(cv::Mat& img, const Ellipse& e, const cv::Scalar& colour, int thickness,
          const std::string& label) {
  constexpr int kShift = 4;
  cv::ellipse(img, cv::Point(int(std::lround(e.cx * 16)), int(std::lround(e.cy * 16))),
              cv::Size(int(std::lround(e.a * 16)), int(std::lround(e.b * 16))),
              e.theta * 180.0 / M_PI, 0, 360, colour, thickness, cv::LINE_AA, kShift);
  if (!label.empty())
    cv::putText(img, label, cv::Point(int(e.cx) - 4, int(e.cy) + 4), cv::FONT_HERSHEY_PLAIN, 0.9,
                colour, 1, cv::LINE_AA);
}

nlohmann::json ellipse_json(const Ellipse& e) {
  return {
      {"cx", e.cx}, {"cy", e.cy}, {"a", e.a}, {"b", e.b}, {"theta_deg", e.theta * 180.0 / M_PI}};
}

EllipseParams our_params(const EvalEllipsesOptions& opt) {
  EllipseParams params;
  params.max_residual = opt.max_residual;
  if (opt.loose_completion) params = loose_completion(params);
  return opt.paper_validation ? paper_validation(params) : params;
}

// --synthetic N: both detectors on N occlusion scenes (photo_eval.h), recall by the visible
// fraction of each outline, and false detections (matching no ellipse at min_iou).
int run_synthetic(const EvalEllipsesOptions& opt) {
  const EllipseParams params = our_params(opt);
  if (auto e = params.validate(); !e.empty()) return fail(e);
  EllipseDetector ours(params);
  constexpr double kMinIou = 0.8;
  constexpr int kBins = 4;
  const char* bin_names[kBins] = {"at least 0.9", "0.6 - 0.9", "0.4 - 0.6", "below 0.4"};
  auto bin_of = [](double v) { return v >= 0.9 ? 0 : v >= 0.6 ? 1 : v >= 0.4 ? 2 : 3; };
  int truth[kBins] = {}, found[2][kBins] = {}, false_pos[2] = {};
  double ms[2] = {};
  if (!opt.overlay_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(opt.overlay_dir, ec);
    if (ec) return fail(fmt::format("cannot create {}: {}", opt.overlay_dir, ec.message()));
  }
  int overlays = 0;
  for (int i = 0; i < opt.synthetic; ++i) {
    const unsigned seed = opt.seed + unsigned(i);
    const eval::OcclusionScene sc = eval::occlusion_scene(seed);
    for (double v : sc.visible) ++truth[bin_of(v)];
    std::vector<Ellipse> det[2];
    std::vector<bool> truth_found(sc.ellipses.size(), false);
    bool any_false = false;
    for (int d = 0; d < 2; ++d) {
      const auto t0 = Clock::now();
      det[d] = d == 0 ? ours.detect(sc.image) : eval::edge_drawing_ellipses(sc.image);
      ms[d] += std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
      std::vector<int> f2t;
      eval::match_ellipses(sc.ellipses, det[d], kMinIou, &f2t);
      for (int t : f2t) {
        if (t >= 0) {
          ++found[d][bin_of(sc.visible[size_t(t)])];
          if (d == 0) truth_found[size_t(t)] = true;
        } else {
          ++false_pos[d];
          any_false = any_false || d == 0;
        }
      }
    }
    // --overlay: the scenes where we missed an outline that is at least 60 % visible, or found
    // a false one: truth green with its visible share (%), ours red on the left, EdgeDrawing
    // blue on the right.
    bool missed = false;
    for (size_t t = 0; t < sc.ellipses.size(); ++t)
      missed = missed || (!truth_found[t] && sc.visible[t] >= 0.6);
    if (!opt.overlay_dir.empty() && (missed || any_false)) {
      cv::Mat panel[2];
      for (int d = 0; d < 2; ++d) {
        cv::cvtColor(sc.image, panel[d], cv::COLOR_GRAY2BGR);
        for (size_t t = 0; t < sc.ellipses.size(); ++t)
          draw(panel[d], sc.ellipses[t], {0, 200, 0}, 3,
               fmt::format("{:.0f}", 100 * sc.visible[t]));
        for (const Ellipse& e : det[d])
          draw(panel[d], e, d == 0 ? cv::Scalar{0, 0, 255} : cv::Scalar{255, 80, 0}, 1, "");
      }
      cv::Mat img;
      cv::hconcat(panel[0], panel[1], img);
      const auto out =
          std::filesystem::path(opt.overlay_dir) / fmt::format("synthetic_{}.png", seed);
      cv::imwrite(out.string(), img);
      ++overlays;
    }
    if (!opt.json && (i + 1) % 50 == 0)
      fmt::print(stderr, "  {} of {} scenes\n", i + 1, opt.synthetic);
  }
  if (opt.json) {
    nlohmann::json j = {{"scenes", opt.synthetic}, {"seed", opt.seed}, {"min_iou", kMinIou}};
    for (int b = 0; b < kBins; ++b)
      j["visible"].push_back({{"bin", bin_names[b]},
                              {"truth", truth[b]},
                              {"ours", found[0][b]},
                              {"edgedrawing", found[1][b]}});
    j["false"] = {{"ours", false_pos[0]}, {"edgedrawing", false_pos[1]}};
    j["ms"] = {{"ours", ms[0]}, {"edgedrawing", ms[1]}};
    fmt::print("{}\n", j.dump());
    return 0;
  }
  fmt::print("{} synthetic occlusion scenes from seed {} (IoU >= {:.2f} counts as found)\n",
             opt.synthetic, opt.seed, kMinIou);
  fmt::print("  {:<16} {:>6} {:>6} {:>12}\n", "outline visible", "truth", "ours", "EdgeDrawing");
  for (int b = 0; b < kBins; ++b)
    fmt::print("  {:<16} {:>6} {:>6} {:>12}\n", bin_names[b], truth[b], found[0][b], found[1][b]);
  fmt::print("  {:<16} {:>6} {:>6} {:>12}\n", "false", "-", false_pos[0], false_pos[1]);
  fmt::print("  {:<16} {:>6} {:>6.0f} {:>12.0f}\n", "ms in all", "-", ms[0], ms[1]);
  if (!opt.overlay_dir.empty())
    fmt::print("{} scenes with a miss (>= 60 % visible) or a false ellipse drawn in {}\n", overlays,
               opt.overlay_dir);
  return 0;
}

int run_eval_ellipses(const EvalEllipsesOptions& opt) {
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_ERROR);
  if (opt.repeat < 1) return fail("--repeat must be at least 1");
  if (opt.synthetic < 0) return fail("--synthetic must be >= 0");
  if (opt.synthetic > 0) return run_synthetic(opt);
  auto set = eval::load_photo_truth(opt.truth);
  if (!set) return fail(set.error());
  // A relative source_dir in the truth file is relative to the truth file's own directory.
  std::string dir = opt.source_dir;
  if (dir.empty() && !set->source_dir.empty()) {
    const std::filesystem::path sd(set->source_dir);
    dir = sd.is_absolute()
              ? sd.string()
              : (std::filesystem::path(opt.truth).parent_path() / sd).lexically_normal().string();
  }
  std::error_code ec;
  if (!dir.empty() && !std::filesystem::is_directory(dir, ec))
    return fail(fmt::format(
        "{}: no such directory (the photographs come with Debian packages: `make eval-photos` "
        "fetches them and runs this)",
        dir));
  if (!opt.overlay_dir.empty()) {
    std::filesystem::create_directories(opt.overlay_dir, ec);
    if (ec) return fail(fmt::format("cannot create {}: {}", opt.overlay_dir, ec.message()));
  }

  const EllipseParams params = our_params(opt);
  if (auto e = params.validate(); !e.empty()) return fail(e);
  EllipseDetector ours(params);
  int status = 0, evaluated = 0;
  eval::MatchCount total_ours, total_ed;
  std::vector<double> ms_ours, ms_ed;
  nlohmann::json images = nlohmann::json::array();
  std::string draft = fmt::format(
      "# Draft truth from `alight eval ellipses --draft`: every ellipse that either\n"
      "# detector found (duplicates merged at IoU >= min_iou), numbered as in the overlay's\n"
      "# p<i>. Delete the false ones, add the missed ones, and say in each note what was\n"
      "# labelled.\n"
      "source_dir: {}\nmin_iou: {}\nimages:\n",
      dir, set->min_iou);
  if (!opt.json)
    fmt::print("{:<24} {:>9} {:>5} | {:>5} {:>5} {:>8} | {:>5} {:>5} {:>8}\n", "image", "size",
               "truth", "ours", "false", "ms", "ED", "false", "ms");
  for (const eval::PhotoTruth& t : set->images) {
    const std::filesystem::path p = std::filesystem::path(t.file).is_absolute()
                                        ? std::filesystem::path(t.file)
                                        : std::filesystem::path(dir) / t.file;
    cv::Mat gray;
    try {
      gray = cv::imread(p.string(), cv::IMREAD_GRAYSCALE);
    } catch (const cv::Exception&) {
      gray.release();
    }
    if (gray.empty()) {
      status =
          fail(fmt::format("{}: cannot read image (missing, unreadable or corrupt)", p.string()));
      continue;
    }
    ++evaluated;
    const Run a = run_detector(gray, t, set->min_iou, opt.repeat,
                               [&](const cv::Mat& g) { return ours.detect(g); });
    const Run b = run_detector(gray, t, set->min_iou, opt.repeat,
                               [](const cv::Mat& g) { return eval::edge_drawing_ellipses(g); });
    for (auto [total, r] : {std::pair{&total_ours, &a}, std::pair{&total_ed, &b}}) {
      total->truth += r->count.truth;
      total->found += r->count.found;
      total->true_pos += r->count.true_pos;
      total->false_pos += r->count.false_pos;
      total->ignored += r->count.ignored;
    }
    ms_ours.push_back(a.ms);
    ms_ed.push_back(b.ms);
    if (opt.json) {
      nlohmann::json j = {{"image", t.file},
                          {"width", gray.cols},
                          {"height", gray.rows},
                          {"truth", t.ellipses.size()}};
      for (auto [name, r] : {std::pair{"ours", &a}, std::pair{"edgedrawing", &b}}) {
        nlohmann::json d = {{"found", r->count.found},
                            {"true", r->count.true_pos},
                            {"false", r->count.false_pos},
                            {"ignored", r->count.ignored},
                            {"ms", r->ms}};
        if (opt.detections) {
          d["ellipses"] = nlohmann::json::array();
          for (size_t i = 0; i < r->found.size(); ++i) {
            nlohmann::json e = ellipse_json(r->found[i]);
            e["truth_index"] = r->match[i];
            d["ellipses"].push_back(e);
          }
        }
        j[name] = d;
      }
      images.push_back(j);
    } else {
      fmt::print("{:<24} {:>9} {:>5} | {:>5} {:>5} {:>8.2f} | {:>5} {:>5} {:>8.2f}\n", t.file,
                 fmt::format("{}x{}", gray.cols, gray.rows), t.ellipses.size(), a.count.true_pos,
                 a.count.false_pos, a.ms, b.count.true_pos, b.count.false_pos, b.ms);
      if (opt.detections)
        for (auto [name, r] : {std::pair{"ours", &a}, std::pair{"ED", &b}})
          for (size_t i = 0; i < r->found.size(); ++i) {
            const Ellipse& e = r->found[i];
            fmt::print(
                "    {:<4} {:>2}: [{:.1f}, {:.1f}, {:.1f}, {:.1f}, {:.1f}] res {:.3f} cover {:.2f} "
                "normal {:.2f} grad {:.3f} support {:>3} {}\n",
                name, i, e.cx, e.cy, e.a, e.b, e.theta * 180.0 / M_PI, e.residual, e.coverage,
                e.normal_coverage, e.gradient_deviation, e.support,
                r->match[i] >= 0    ? fmt::format("= truth {}", r->match[i])
                : r->match[i] == -1 ? std::string("false")
                                    : std::string("ignored"));
          }
    }
    // The union of both detectors' ellipses (ours first), for labelling.
    std::vector<std::pair<Ellipse, std::string>> pool;
    for (auto [name, r] : {std::pair{"ours", &a}, std::pair{"ED", &b}})
      for (const Ellipse& e : r->found) {
        bool dup = false;
        for (auto& [q, who] : pool)
          if (eval::ellipse_iou(q, e) >= set->min_iou) {
            dup = true;
            if (who.find(name) == std::string::npos) {
              // Found by both: the label is their mean, so that neither is favoured.
              who += std::string("+") + name;
              double dth = std::remainder(e.theta - q.theta, M_PI);
              q.cx = 0.5 * (q.cx + e.cx);
              q.cy = 0.5 * (q.cy + e.cy);
              q.a = 0.5 * (q.a + e.a);
              q.b = 0.5 * (q.b + e.b);
              q.theta += 0.5 * dth;
            }
            break;
          }
        if (!dup) pool.push_back({e, name});
      }
    if (!opt.draft.empty()) {
      draft += fmt::format("  - file: {}\n    note: \"\"\n    ellipses:\n", t.file);
      for (size_t i = 0; i < pool.size(); ++i) {
        const Ellipse& e = pool[i].first;
        draft += fmt::format("      - [{:.1f}, {:.1f}, {:.1f}, {:.1f}, {:.1f}]  # p{} {}\n", e.cx,
                             e.cy, e.a, e.b, e.theta * 180.0 / M_PI, i, pool[i].second);
      }
    }
    if (!opt.overlay_dir.empty() && !opt.draft.empty()) {
      // The pool, twice the size for small pictures, each numbered p<i> beside its outline.
      const int k = std::max(1, 1000 / std::max(gray.cols, gray.rows));
      cv::Mat img;
      cv::resize(gray, img, {}, k, k, cv::INTER_LINEAR);
      cv::cvtColor(img, img, cv::COLOR_GRAY2BGR);
      for (size_t i = 0; i < pool.size(); ++i) {
        Ellipse e = pool[i].first;
        e.cx = (e.cx + 0.5) * k - 0.5;
        e.cy = (e.cy + 0.5) * k - 0.5;
        e.a *= k;
        e.b *= k;
        const cv::Scalar colour = i % 2 ? cv::Scalar(0, 0, 255) : cv::Scalar(255, 0, 200);
        draw(img, e, colour, 1, "");
        cv::putText(img, fmt::format("p{}", i), cv::Point(int(e.cx - 8), int(e.cy + 5)),
                    cv::FONT_HERSHEY_SIMPLEX, 0.5, colour, 1, cv::LINE_AA);
      }
      const auto out = std::filesystem::path(opt.overlay_dir) / (p.stem().string() + "_pool.png");
      cv::imwrite(out.string(), img);
    }
    if (!opt.overlay_dir.empty()) {
      // Truth thick green, ignored thick yellow, ours red (index "o<i>"), EdgeDrawing blue
      // ("e<i>").
      cv::Mat img;
      cv::cvtColor(gray, img, cv::COLOR_GRAY2BGR);
      for (size_t i = 0; i < t.ellipses.size(); ++i) draw(img, t.ellipses[i], {0, 200, 0}, 3, "");
      for (const Ellipse& e : t.ignore) draw(img, e, {0, 200, 200}, 3, "");  // ignored: yellow
      for (size_t i = 0; i < a.found.size(); ++i)
        draw(img, a.found[i], {0, 0, 255}, 1, fmt::format("o{}", i));
      for (size_t i = 0; i < b.found.size(); ++i)
        draw(img, b.found[i], {255, 80, 0}, 1, fmt::format("e{}", i));
      const auto out =
          std::filesystem::path(opt.overlay_dir) / (p.stem().string() + "_compare.png");
      cv::imwrite(out.string(), img);
    }
  }
  if (evaluated == 0) return fail("no image could be evaluated");
  if (!opt.draft.empty()) {
    std::ofstream out(opt.draft);
    out << draft;
    if (!out) return fail(fmt::format("cannot write {}", opt.draft));
  }

  auto recall = [](const eval::MatchCount& m) {
    return m.truth > 0 ? double(m.true_pos) / m.truth : 0.0;
  };
  auto precision = [](const eval::MatchCount& m) {  // ignored detections count neither way
    const int judged = m.true_pos + m.false_pos;
    return judged > 0 ? double(m.true_pos) / judged : 1.0;
  };
  const double med_ours = median(ms_ours), med_ed = median(ms_ed);
  double sum_ours = 0, sum_ed = 0;
  for (double v : ms_ours) sum_ours += v;
  for (double v : ms_ed) sum_ed += v;
  const bool more = total_ours.true_pos >= total_ed.true_pos;
  const bool fewer_false = total_ours.false_pos <= total_ed.false_pos;
  const bool faster = sum_ours < sum_ed;
  if (opt.json) {
    nlohmann::json j = {{"images", images}, {"evaluated", evaluated}, {"min_iou", set->min_iou}};
    for (auto [name, m, med, sum] : {std::tuple{"ours", &total_ours, med_ours, sum_ours},
                                     std::tuple{"edgedrawing", &total_ed, med_ed, sum_ed}})
      j[name] = {{"truth", m->truth},          {"found", m->found},     {"true", m->true_pos},
                 {"false", m->false_pos},      {"ignored", m->ignored}, {"recall", recall(*m)},
                 {"precision", precision(*m)}, {"ms_median", med},      {"ms_total", sum}};
    j["edgedrawing_over_ours_time"] = sum_ours > 0 ? sum_ed / sum_ours : 0.0;
    j["targets_met"] = more && fewer_false && faster;
    fmt::print("{}\n", j.dump());
  } else {
    fmt::print("\n{} photographs, {} labelled ellipses (IoU >= {:.2f} counts as found)\n",
               evaluated, total_ours.truth, set->min_iou);
    for (auto [name, m, med, sum] : {std::tuple{"ours       ", &total_ours, med_ours, sum_ours},
                                     std::tuple{"EdgeDrawing", &total_ed, med_ed, sum_ed}})
      fmt::print(
          "  {}: found {:>3} of {} (recall {:.3f}), false {:>3} (precision {:.3f}), {:.2f} ms "
          "median, {:.1f} ms in all\n",
          name, m->true_pos, m->truth, recall(*m), m->false_pos, precision(*m), med, sum);
    fmt::print("  EdgeDrawing's time over ours: {:.2f}x\n", sum_ours > 0 ? sum_ed / sum_ours : 0.0);
    fmt::print("Targets (issue 2, the bare detector on photographs):\n");
    fmt::print("  [{}] at least as many ellipses as EdgeDrawing   {} >= {}\n",
               more ? "pass" : "FAIL", total_ours.true_pos, total_ed.true_pos);
    fmt::print("  [{}] no more false ones                        {} <= {}\n",
               fewer_false ? "pass" : "FAIL", total_ours.false_pos, total_ed.false_pos);
    fmt::print("  [{}] less time per image                       {:.1f} < {:.1f} ms in all\n",
               faster ? "pass" : "FAIL", sum_ours, sum_ed);
  }
  return status;
}

const CommandRegistrar kRegistrar{
    "32-eval-ellipses", [](CLI::App& app, std::function<int()>* run) {
      CLI::App* eval =
          group_command(app, "eval", "Evaluations that print figures (detection, landing)");
      auto* cmd = eval->add_subcommand("ellipses",
                                       "The bare ellipse detector beside OpenCV's EdgeDrawing on "
                                       "photographs with hand-labelled ellipses");
      auto opt = std::make_shared<EvalEllipsesOptions>();
      cmd->add_option("--truth", opt->truth, "Truth file (YAML: source_dir, min_iou, images)")
          ->capture_default_str();
      cmd->add_option("--images", opt->source_dir,
                      "Directory of the images (default: the truth file's source_dir)");
      cmd->add_option(
             "--max-residual", opt->max_residual,
             "Our detector's residual threshold (ElliFit rho; the paper's 0.075 by default)")
          ->capture_default_str();
      cmd->add_option("--synthetic", opt->synthetic,
                      "Instead of the photographs: N synthetic scenes of overlapping ellipses with "
                      "exact truth, recall by how much of each outline is visible");
      cmd->add_option("--seed", opt->seed, "First synthetic scene")->capture_default_str();
      cmd->add_flag(
          "--paper-validation", opt->paper_validation,
          "Our detector with the paper's validation alone (no normal-coverage and gradient "
          "checks, as in the landpad pipeline)");
      cmd->add_flag("--loose-completion", opt->loose_completion,
                    "Our detector with the wider completion band for chains turning less than half "
                    "a turn in the first pass too, not only in the second "
                    "(EllipseParams::completion_loose_band)");
      cmd->add_option("--repeat", opt->repeat,
                      "Timed runs per image and detector (the median counts)")
          ->capture_default_str();
      cmd->add_option(
          "--overlay", opt->overlay_dir,
          "Write <DIR>/<name>_compare.png: truth green, ours red, EdgeDrawing blue (--synthetic: "
          "synthetic_<seed>.png for scenes with a miss or a false ellipse)");
      cmd->add_flag("--detections", opt->detections,
                    "Also list every detection and what it matched");
      cmd->add_flag("--json", opt->json, "One JSON object with all figures");
      cmd->add_option(
          "--draft", opt->draft,
          "Write a truth draft (both detectors' ellipses, merged) to label by hand; with "
          "--overlay also <DIR>/<name>_pool.png with their numbers");
      cmd->callback([run, opt] { *run = [opt] { return run_eval_ellipses(*opt); }; });
    }};

}  // namespace
}  // namespace alight::cli
