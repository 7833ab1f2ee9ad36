// `alight ellipses IMAGE... [--json] [--overlay DIR]`: the bare ellipse detector (paper sec. 4.1,
// step 2 of the pipeline) on any image, without calibration.
#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "alight/ellipse/detector.h"
#include "command.h"

namespace alight::cli {
namespace {

struct EllipsesOptions {
  std::vector<std::string> images;
  bool json = false;
  bool stats = false;
  bool debug = false;
  std::string overlay_dir;
  double max_residual = EllipseParams{}.max_residual;
  bool paper_validation = false;
  bool loose_completion = false;  // the loose completion round in the first pass too (detector.h)
};

void draw_overlay(const cv::Mat& gray, const std::vector<Ellipse>& found, const std::string& path,
                  const EllipseDetector* debug) {
  cv::Mat img;
  if (gray.channels() == 1)
    cv::cvtColor(gray, img, cv::COLOR_GRAY2BGR);
  else
    img = gray.clone();
  if (debug) {  // edges dimmed, arcs coloured by polarity (yellow brighter inside, cyan darker)
    img *= 0.5;
    img.setTo(cv::Scalar(0, 0, 160), debug->edges());
    for (const auto& [pts, pol] : debug->arcs()) {
      const cv::Scalar c = pol > 0   ? cv::Scalar(0, 255, 255)
                           : pol < 0 ? cv::Scalar(255, 255, 0)
                                     : cv::Scalar(255, 0, 255);
      for (const auto& p : pts) {
        const int x = int(std::lround(p.x)), y = int(std::lround(p.y));
        if (x >= 0 && y >= 0 && x < img.cols && y < img.rows)
          img.at<cv::Vec3b>(y, x) = cv::Vec3b(uint8_t(c[0]), uint8_t(c[1]), uint8_t(c[2]));
      }
      if (!pts.empty())
        cv::circle(img, cv::Point(int(pts.front().x), int(pts.front().y)), 1,
                   cv::Scalar(255, 255, 255), cv::FILLED);
    }
  }
  constexpr int kShift = 4;
  for (size_t i = 0; i < found.size(); ++i) {
    const Ellipse& e = found[i];
    cv::ellipse(img, cv::Point(int(std::lround(e.cx * 16)), int(std::lround(e.cy * 16))),
                cv::Size(int(std::lround(e.a * 16)), int(std::lround(e.b * 16))),
                e.theta * 180.0 / M_PI, 0, 360, cv::Scalar(0, 255, 0), 1, cv::LINE_AA, kShift);
    cv::putText(img, std::to_string(i), cv::Point(int(e.cx) + 3, int(e.cy) - 3),
                cv::FONT_HERSHEY_PLAIN, 0.9, cv::Scalar(0, 0, 255), 1, cv::LINE_AA);
  }
  cv::imwrite(path, img);
}

int run_ellipses(const EllipsesOptions& opt) {
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_ERROR);  // our own error lines
  EllipseParams params;
  params.max_residual = opt.max_residual;
  if (opt.paper_validation) params = paper_validation(params);
  if (opt.loose_completion) params = loose_completion(params);
  if (auto e = params.validate(); !e.empty()) return fail(e);
  EllipseDetector detector(params);
  int status = 0;
  if (!opt.overlay_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(opt.overlay_dir, ec);
    if (ec)
      return fail(
          fmt::format("cannot create overlay directory {}: {}", opt.overlay_dir, ec.message()));
  }
  for (const std::string& path : opt.images) {
    cv::Mat gray;
    std::error_code fs_ec;
    if (!std::filesystem::is_regular_file(path, fs_ec)) {
      status = fail(fmt::format("{}: no such file", path));
      continue;
    }
    try {
      gray = cv::imread(path, cv::IMREAD_GRAYSCALE);
    } catch (const cv::Exception&) {
      gray.release();
    }
    if (gray.empty()) {
      status = fail(fmt::format("{}: cannot read image (missing, unreadable or corrupt)", path));
      continue;
    }
    EllipseStats st;
    const auto t0 = std::chrono::steady_clock::now();
    const auto found = detector.detect(gray, &st);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (opt.json) {
      nlohmann::json j;
      j["image"] = path;
      j["ellipses"] = nlohmann::json::array();
      for (const Ellipse& e : found)
        j["ellipses"].push_back({{"cx", e.cx},
                                 {"cy", e.cy},
                                 {"a", e.a},
                                 {"b", e.b},
                                 {"theta_deg", e.theta * 180.0 / M_PI},
                                 {"residual", e.residual},
                                 {"coverage", e.coverage},
                                 {"normal_coverage", e.normal_coverage},
                                 {"gradient_deviation", e.gradient_deviation},
                                 {"support", e.support}});
      j["ms"] = ms;
      fmt::print("{}\n", j.dump());
    } else {
      fmt::print("{}: {}x{}, {} ellipse(s), {:.2f} ms\n", path, gray.cols, gray.rows, found.size(),
                 ms);
      if (!found.empty())
        fmt::print("  {:>3} {:>9} {:>9} {:>8} {:>8} {:>9} {:>8} {:>6} {:>6} {:>6} {:>7}\n", "#",
                   "cx", "cy", "a", "b", "theta_deg", "residual", "cover", "normal", "grad",
                   "support");
      for (size_t i = 0; i < found.size(); ++i) {
        const Ellipse& e = found[i];
        fmt::print(
            "  {:>3} {:>9.2f} {:>9.2f} {:>8.2f} {:>8.2f} {:>9.2f} {:>8.4f} {:>6.2f} {:>6.2f} "
            "{:>6.3f} "
            "{:>7}\n",
            i, e.cx, e.cy, e.a, e.b, e.theta * 180.0 / M_PI, e.residual, e.coverage,
            e.normal_coverage, e.gradient_deviation, e.support);
      }
    }
    if (opt.stats) {
      fmt::print(
          stderr,
          "  edges {:.3f} link {:.3f} lines {:.3f} curves {:.3f} group+fit {:.3f} nms {:.3f} "
          "total {:.3f} ms | canny {:.0f}/{:.0f} edge_px {} contours {} vertices {} arcs {} "
          "groups {} fits {} candidates {}\n",
          st.edges_ms, st.link_ms, st.lines_ms, st.curves_ms, st.group_ms, st.nms_ms, st.total_ms,
          st.canny_low, st.canny_high, st.edge_pixels, st.contours, st.vertices, st.arcs, st.groups,
          st.fits, st.candidates);
    }
    if (!opt.overlay_dir.empty()) {
      const auto out = std::filesystem::path(opt.overlay_dir) /
                       (std::filesystem::path(path).stem().string() + "_ellipses.png");
      draw_overlay(gray, found, out.string(), opt.debug ? &detector : nullptr);
    }
  }
  return status;
}

const CommandRegistrar kRegistrar{
    "20-ellipses", [](CLI::App& app, std::function<int()>* run) {
      auto* cmd = app.add_subcommand(
          "ellipses", "Detect ellipses in images (the bare detector, no calibration)");
      auto opt = std::make_shared<EllipsesOptions>();
      cmd->add_option("images", opt->images, "Image files")->required();
      cmd->add_flag("--json", opt->json, "One JSON line per image");
      cmd->add_option("--overlay", opt->overlay_dir,
                      "Write <DIR>/<name>_ellipses.png with the ellipses drawn");
      cmd->add_option("--max-residual", opt->max_residual,
                      "Keep ellipses whose ElliFit residual rho is below this (the paper's 0.075; "
                      "`make eval-photos` measures others, see README)")
          ->capture_default_str();
      cmd->add_flag("--paper-validation", opt->paper_validation,
                    "The paper's validation alone: without the normal-coverage and gradient checks "
                    "that keep texture out on photographs (the landpad pipeline's setting)");
      cmd->add_flag("--loose-completion", opt->loose_completion,
                    "Ellipse-guided completion with the wider band for chains turning less than "
                    "half a turn in the first pass too, not only in the second "
                    "(EllipseParams::completion_loose_band)");
      cmd->add_flag("--stats", opt->stats, "Per-step timings and counts on stderr");
      cmd->add_flag("--debug", opt->debug, "Overlay also shows edges and arcs (with --overlay)");
      cmd->callback([run, opt] { *run = [opt] { return run_ellipses(*opt); }; });
    }};

}  // namespace
}  // namespace alight::cli
