// `alight calibrate --images DIR|--recording DIR --board COLSxROWS --square M --out FILE.yaml`:
// chessboard calibration (camera/calibration.h) written as the camera_info YAML the rest of
// alight reads. --recording takes a folder of `alight ardrone record` (the video is decoded) or
// of `alight sim --record` / `alight ardrone export` (frames.csv), every --every-th frame of the
// chosen camera.
#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgcodecs.hpp>

#include "alight/ardrone/flight_recording.h"
#include "alight/camera/calibration.h"
#include "alight/sim/recording.h"
#include "cli_util.h"
#include "command.h"
#include "recording_meta.h"

namespace alight::cli {
namespace {

namespace fs = std::filesystem;

struct CalibrateArgs {
  std::string images, recording, board, out, camera_name, camera = "front";
  double square_m = 0;
  int every = 10;
  bool fix_k3 = false;
  bool json = false;
};

struct Candidate {
  std::string name;
  cv::Mat image;
};

bool is_image_file(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp" || ext == ".pgm" ||
         ext == ".ppm" || ext == ".tif" || ext == ".tiff";
}

Result<std::vector<Candidate>> images_from_folder(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return make_error(fmt::format("--images {}: no such folder", dir));
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.is_regular_file() && is_image_file(e.path())) files.push_back(e.path());
  if (ec) return make_error(fmt::format("--images {}: {}", dir, ec.message()));
  std::sort(files.begin(), files.end());
  if (files.empty()) return make_error(fmt::format("--images {}: no image files (png, jpg, ...)", dir));
  std::vector<Candidate> out;
  for (const auto& f : files) {
    cv::Mat img = cv::imread(f.string(), cv::IMREAD_GRAYSCALE);
    if (img.empty()) return make_error(fmt::format("{}: cannot read the image", f.string()));
    out.push_back({f.filename().string(), std::move(img)});
  }
  return out;
}

Result<std::vector<Candidate>> images_from_recording(const std::string& dir, CameraId camera,
                                                     int every) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return make_error(fmt::format("--recording {}: no such folder", dir));
  std::vector<Candidate> out;
  std::size_t seen = 0;
  if (ardrone::is_flight_recording_dir(dir)) {
    auto rec = ardrone::load_flight_recording(dir);
    if (!rec) return make_error(rec.error());
    if (rec->video_chunks.empty())
      return make_error(fmt::format("--recording {}: the recording has no video", dir));
    ardrone::ReplayParams rp;
    rp.decoder.initial_camera = recording_start_camera(dir);
    ardrone::ReplaySink sink;
    sink.frame = [&](VideoFrame f) {
      if (f.camera != camera) return;
      if (seen++ % static_cast<std::size_t>(every) != 0) return;
      out.push_back({fmt::format("frame {}", f.frame_number), std::move(f.image)});
    };
    auto st = ardrone::replay_flight_recording(*rec, rp, sink);
    if (!st) return make_error(st.error());
  } else {
    auto rec = load_recording(dir);
    if (!rec) return make_error(rec.error());
    for (const auto& f : rec->frames) {
      if (f.camera != camera) continue;
      if (seen++ % static_cast<std::size_t>(every) != 0) continue;
      const fs::path p = fs::path(f.path).is_absolute() ? fs::path(f.path) : fs::path(dir) / f.path;
      const fs::path file = fs::exists(p) ? p : fs::path(f.path);
      cv::Mat img = cv::imread(file.string(), cv::IMREAD_GRAYSCALE);
      if (img.empty()) return make_error(fmt::format("{}: cannot read the image", file.string()));
      out.push_back({fmt::format("frame {}", f.frame_number), std::move(img)});
    }
  }
  if (out.empty())
    return make_error(fmt::format("--recording {}: no {} camera frames", dir, to_string(camera)));
  return out;
}

int run_calibrate(const CalibrateArgs& a) {
  if (a.images.empty() == a.recording.empty()) return fail("give one of --images DIR or --recording DIR");
  auto size = parse_board_size(a.board);
  if (!size) return fail("--board " + size.error());
  CalibrationParams p;
  p.board = {size->first, size->second, a.square_m};
  p.fix_k3 = a.fix_k3;
  if (auto e = p.validate(); !e.empty()) return fail(fmt::format("--board/--square: {}", e));
  if (a.every < 1) return fail("--every must be at least 1");
  auto camera = parse_camera_id(a.camera);
  if (!camera) return fail("--camera " + camera.error());
  if (a.out.empty()) return fail("--out FILE.yaml is required");

  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
  auto candidates =
      a.images.empty() ? images_from_recording(a.recording, *camera, a.every) : images_from_folder(a.images);
  if (!candidates) return fail(candidates.error());

  // Step 1. Find the board in every image.
  const cv::Size image_size = (*candidates)[0].image.size();
  std::vector<CalibrationView> views;
  std::vector<std::string> without_board;
  for (const auto& c : *candidates) {
    if (c.image.size() != image_size)
      return fail(fmt::format("{}: {}x{} pixels, the first image is {}x{}", c.name, c.image.cols,
                              c.image.rows, image_size.width, image_size.height));
    auto corners = find_chessboard(c.image, p.board);
    if (corners) {
      views.push_back({c.name, std::move(*corners)});
    } else {
      without_board.push_back(c.name);
    }
  }
  if (views.empty())
    return fail(fmt::format(
        "no {}x{} chessboard found in {} images (--board counts inner corners: a board of 10x7 "
        "squares is 9x6)",
        p.board.cols, p.board.rows, candidates->size()));

  // Step 2. Calibrate.
  std::string name = a.camera_name;
  if (name.empty()) name = a.recording.empty() ? "camera" : fmt::format("ardrone2_{}", to_string(*camera));
  auto r = calibrate_chessboard(views, image_size, p, name);
  if (!r) return fail(r.error());
  if (auto s = save_camera_info(r->camera, a.out); !s) return fail(s.error());

  const CameraInfo& c = r->camera;
  if (a.json) {
    nlohmann::json jv = nlohmann::json::array();
    for (const auto& v : r->views)
      jv.push_back({{"name", v.name},
                    {"used", v.used},
                    {"rms_px", round_to(v.rms_px, 4)},
                    {"tilt_deg", round_to(v.tilt_deg, 2)},
                    {"distance_m", round_to(v.distance_m, 4)}});
    const nlohmann::json j = {
        {"out", a.out},
        {"camera_name", c.camera_name},
        {"width", c.width},
        {"height", c.height},
        {"fx", c.fx},
        {"fy", c.fy},
        {"cx", c.cx},
        {"cy", c.cy},
        {"distortion", c.dist},
        {"rms_px", round_to(r->rms_px, 4)},
        {"images", candidates->size()},
        {"views_without_board", without_board.size()},
        {"views_used", r->views_used},
        {"views_rejected", r->views_rejected},
        {"coverage", round_to(r->coverage, 3)},
        {"tilt_variety_deg", round_to(r->tilt_variety_deg, 2)},
        {"warnings", r->warnings},
        {"views", jv}};
    fmt::print("{}\n", j.dump());
  } else {
    for (const auto& n : without_board) fmt::print("{}: no board\n", n);
    for (const auto& v : r->views)
      fmt::print("{}: {} error {:.3f} px, tilt {:.1f} deg, {:.2f} m\n", v.name,
                 v.used ? "used," : "REJECTED (outlier),", v.rms_px, v.tilt_deg, v.distance_m);
    fmt::print(
        "{} images: {} with the board, {} used, {} rejected as outliers, {} without a board\n",
        candidates->size(), views.size(), r->views_used, r->views_rejected, without_board.size());
    fmt::print("RMS reprojection error {:.3f} px\n", r->rms_px);
    fmt::print("{}x{}: fx {:.3f} fy {:.3f} cx {:.3f} cy {:.3f}\n", c.width, c.height, c.fx, c.fy,
               c.cx, c.cy);
    fmt::print("plumb_bob k1 {:.6f} k2 {:.6f} p1 {:.6f} p2 {:.6f} k3 {:.6f}\n", c.dist[0],
               c.dist[1], c.dist[2], c.dist[3], c.dist[4]);
    fmt::print("coverage {:.0f} % of the image, tilt variety {:.1f} deg\n", 100.0 * r->coverage,
               r->tilt_variety_deg);
    fmt::print("wrote {}\n", a.out);
  }
  for (const auto& w : r->warnings) fmt::print(stderr, "alight calibrate: warning: {}\n", w);
  return 0;
}

const CommandRegistrar kRegistrar{
    "65-calibrate", [](CLI::App& app, std::function<int()>* run) {
      auto* cmd = app.add_subcommand(
          "calibrate", "Chessboard camera calibration into a camera_info YAML (OpenCV)");
      auto a = std::make_shared<CalibrateArgs>();
      cmd->add_option("--images", a->images, "a folder of images (png, jpg, ...)");
      cmd->add_option("--recording", a->recording,
                      "a recording folder (alight ardrone record, or frames.csv)");
      cmd->add_option("--board", a->board, "inner corners COLSxROWS, e.g. 9x6")->required();
      cmd->add_option("--square", a->square_m, "square side, metres")->required();
      cmd->add_option("--out", a->out, "the camera_info YAML to write")->required();
      cmd->add_option("--camera-name", a->camera_name, "camera_name in the YAML");
      cmd->add_option("--camera", a->camera, "with --recording: front or bottom (default front)");
      cmd->add_option("--every", a->every, "with --recording: every N-th frame (default 10)");
      cmd->add_flag("--fix-k3", a->fix_k3, "estimate k1 k2 p1 p2 only (k3 = 0)");
      cmd->add_flag("--json", a->json, "one JSON object with the result");
      cmd->callback([run, a] { *run = [=] { return run_calibrate(*a); }; });
    }};

}  // namespace
}  // namespace alight::cli
