#include "alight/camera/calibration.h"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "alight/core/stats.h"

namespace alight {

namespace {
constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

std::vector<cv::Point3f> board_points(const ChessboardParams& b) {
  std::vector<cv::Point3f> p;
  p.reserve(static_cast<std::size_t>(b.cols * b.rows));
  for (int r = 0; r < b.rows; ++r)
    for (int c = 0; c < b.cols; ++c)
      p.emplace_back(static_cast<float>(c * b.square_m), static_cast<float>(r * b.square_m), 0.f);
  return p;
}

}  // namespace

std::string ChessboardParams::validate() const {
  if (cols < 2 || rows < 2) return "the board needs at least 2x2 inner corners";
  if (cols > 100 || rows > 100) return "the board has more than 100 inner corners along a side";
  if (!(square_m > 0.0 && square_m < 10.0)) return "the square size must be in (0, 10) m";
  return {};
}

std::string CalibrationParams::validate() const {
  if (auto e = board.validate(); !e.empty()) return e;
  if (min_views < 1) return "min_views must be positive";
  if (coverage_grid < 2 || coverage_grid > 100) return "coverage_grid must be in 2..100";
  if (!(min_coverage >= 0.0 && min_coverage <= 1.0)) return "min_coverage must be in [0, 1]";
  if (!(min_tilt_variety_deg >= 0.0)) return "min_tilt_variety_deg must be >= 0";
  if (!(outlier_factor > 1.0) || !(outlier_min_px > 0.0))
    return "outlier_factor must exceed 1 and outlier_min_px be positive";
  return {};
}

Result<std::pair<int, int>> parse_board_size(const std::string& s) {
  const auto x = s.find_first_of("xX");
  int cols = 0, rows = 0;
  const auto num = [](std::string_view t, int* v) {
    const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), *v);
    return ec == std::errc() && end == t.data() + t.size();
  };
  if (x == std::string::npos || !num(std::string_view(s).substr(0, x), &cols) ||
      !num(std::string_view(s).substr(x + 1), &rows) || cols < 2 || rows < 2)
    return make_error(fmt::format(
        "board '{}': expected COLSxROWS inner corners, e.g. 9x6 (a board of 10x7 squares)", s));
  return std::pair{cols, rows};
}

std::optional<std::vector<cv::Point2f>> find_chessboard(const cv::Mat& image,
                                                        const ChessboardParams& board) {
  if (image.empty() || image.depth() != CV_8U) return std::nullopt;
  cv::Mat gray;
  if (image.channels() == 3) {
    cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  } else if (image.channels() == 1) {
    gray = image;
  } else {
    return std::nullopt;
  }
  std::vector<cv::Point2f> corners;
  const cv::Size size(board.cols, board.rows);
  const int flags = cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE;
  if (!cv::findChessboardCorners(gray, size, corners, flags)) return std::nullopt;
  if (corners.size() != static_cast<std::size_t>(board.cols * board.rows)) return std::nullopt;
  // The search window: half the smallest corner spacing, at most 11 px.
  double spacing = 1e9;
  for (int r = 0; r < board.rows; ++r)
    for (int c = 0; c + 1 < board.cols; ++c) {
      const auto& a = corners[static_cast<std::size_t>(r * board.cols + c)];
      const auto& b = corners[static_cast<std::size_t>(r * board.cols + c + 1)];
      spacing = std::min(spacing, static_cast<double>(cv::norm(a - b)));
    }
  const int win = std::clamp(static_cast<int>(spacing * 0.4), 2, 11);
  cv::cornerSubPix(gray, corners, cv::Size(win, win), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-3));
  return corners;
}

double board_coverage(const std::vector<std::vector<cv::Point2f>>& views, int cols, int rows,
                      cv::Size image_size, int grid) {
  if (grid <= 0 || image_size.width <= 0 || image_size.height <= 0) return 0.0;
  std::vector<std::vector<cv::Point2f>> outlines;
  for (const auto& v : views) {
    if (v.size() != static_cast<std::size_t>(cols * rows)) continue;
    const auto at = [&](int r, int c) { return v[static_cast<std::size_t>(r * cols + c)]; };
    outlines.push_back({at(0, 0), at(0, cols - 1), at(rows - 1, cols - 1), at(rows - 1, 0)});
  }
  int covered = 0;
  for (int gy = 0; gy < grid; ++gy)
    for (int gx = 0; gx < grid; ++gx) {
      const cv::Point2f centre(
          (static_cast<float>(gx) + 0.5f) * static_cast<float>(image_size.width) / static_cast<float>(grid),
          (static_cast<float>(gy) + 0.5f) * static_cast<float>(image_size.height) / static_cast<float>(grid));
      for (const auto& o : outlines)
        if (cv::pointPolygonTest(o, centre, false) >= 0) {
          ++covered;
          break;
        }
    }
  return static_cast<double>(covered) / (grid * grid);
}

namespace {

struct CalibRun {
  cv::Mat K, dist;
  std::vector<cv::Mat> rvecs, tvecs;
  double rms = 0;
};

CalibRun run_opencv(const std::vector<std::vector<cv::Point2f>>& image_points,
                    const std::vector<cv::Point3f>& object, cv::Size size, bool fix_k3) {
  std::vector<std::vector<cv::Point3f>> object_points(image_points.size(), object);
  CalibRun r;
  const int flags = fix_k3 ? cv::CALIB_FIX_K3 : 0;
  r.rms = cv::calibrateCamera(object_points, image_points, size, r.K, r.dist, r.rvecs, r.tvecs,
                              flags,
                              cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS,
                                               100, 1e-12));
  return r;
}

double view_rms(const std::vector<cv::Point2f>& corners, const std::vector<cv::Point3f>& object,
                const CalibRun& r, std::size_t i) {
  std::vector<cv::Point2f> projected;
  cv::projectPoints(object, r.rvecs[i], r.tvecs[i], r.K, r.dist, projected);
  double sum = 0;
  for (std::size_t k = 0; k < corners.size(); ++k) {
    const cv::Point2f d = corners[k] - projected[k];
    sum += d.x * d.x + d.y * d.y;
  }
  return std::sqrt(sum / static_cast<double>(corners.size()));
}

}  // namespace

Result<CalibrationResult> calibrate_chessboard(const std::vector<CalibrationView>& views,
                                               cv::Size image_size, const CalibrationParams& params,
                                               const std::string& camera_name) {
  if (auto e = params.validate(); !e.empty()) return make_error("calibration: " + e);
  if (image_size.width <= 0 || image_size.height <= 0)
    return make_error("calibration: the image size is unknown");
  const std::size_t n_corners = static_cast<std::size_t>(params.board.cols * params.board.rows);
  for (const auto& v : views)
    if (v.corners.size() != n_corners)
      return make_error(fmt::format("calibration: view {} has {} corners, the {}x{} board has {}",
                                    v.name, v.corners.size(), params.board.cols,
                                    params.board.rows, n_corners));
  if (views.size() < 3)
    return make_error(
        fmt::format("calibration: {} view(s) with the board; at least 3 are needed (10 or more "
                    "for a good calibration)",
                    views.size()));
  const auto object = board_points(params.board);

  // Step 1. Calibrate on every view; step 2. reject outlier views and calibrate again.
  std::vector<std::size_t> used(views.size());
  for (std::size_t i = 0; i < views.size(); ++i) used[i] = i;
  CalibRun run;
  std::vector<double> errors;
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<std::vector<cv::Point2f>> pts;
    for (const std::size_t i : used) pts.push_back(views[i].corners);
    try {
      run = run_opencv(pts, object, image_size, params.fix_k3);
    } catch (const cv::Exception& e) {
      return make_error(fmt::format("calibration: OpenCV failed: {}", e.msg));
    }
    errors.clear();
    for (std::size_t k = 0; k < used.size(); ++k)
      errors.push_back(view_rms(views[used[k]].corners, object, run, k));
    if (pass == 1) break;
    const double limit = std::max(params.outlier_factor * median(errors), params.outlier_min_px);
    std::vector<std::size_t> kept;
    for (std::size_t k = 0; k < used.size(); ++k)
      if (errors[k] <= limit) kept.push_back(used[k]);
    if (kept.size() == used.size() || kept.size() < 3) break;
    used = std::move(kept);
  }
  if (!std::isfinite(run.rms) || run.K.empty())
    return make_error("calibration: OpenCV returned no solution");

  CalibrationResult out;
  CameraInfo& cam = out.camera;
  cam.camera_name = camera_name;
  cam.width = image_size.width;
  cam.height = image_size.height;
  cam.fx = run.K.at<double>(0, 0);
  cam.fy = run.K.at<double>(1, 1);
  cam.cx = run.K.at<double>(0, 2);
  cam.cy = run.K.at<double>(1, 2);
  for (int k = 0; k < 5; ++k) cam.dist[static_cast<std::size_t>(k)] = run.dist.at<double>(k);
  if (auto e = cam.validate(); !e.empty())
    return make_error(fmt::format("calibration: the solution is not a valid camera: {}", e));
  out.rms_px = run.rms;

  // Per view: the final model's error and the board pose; outliers get their error from a pose
  // fitted to the final model.
  std::vector<Eigen::Vector3d> normals;
  std::vector<std::vector<cv::Point2f>> used_corners;
  std::size_t k = 0;
  for (std::size_t i = 0; i < views.size(); ++i) {
    CalibrationViewResult vr;
    vr.name = views[i].name;
    cv::Mat rvec, tvec;
    if (k < used.size() && used[k] == i) {
      vr.used = true;
      vr.rms_px = errors[k];
      rvec = run.rvecs[k];
      tvec = run.tvecs[k];
      ++k;
      used_corners.push_back(views[i].corners);
    } else {
      cv::solvePnP(object, views[i].corners, run.K, run.dist, rvec, tvec);
      std::vector<cv::Point2f> projected;
      cv::projectPoints(object, rvec, tvec, run.K, run.dist, projected);
      double sum = 0;
      for (std::size_t c = 0; c < projected.size(); ++c) {
        const cv::Point2f d = views[i].corners[c] - projected[c];
        sum += d.x * d.x + d.y * d.y;
      }
      vr.rms_px = std::sqrt(sum / static_cast<double>(projected.size()));
    }
    cv::Mat R;
    cv::Rodrigues(rvec, R);
    const Eigen::Vector3d n_board_in_cam(R.at<double>(0, 2), R.at<double>(1, 2), R.at<double>(2, 2));
    vr.tilt_deg = std::acos(std::min(1.0, std::abs(n_board_in_cam.z()))) * kRadToDeg;
    vr.distance_m = cv::norm(tvec);
    if (vr.used) normals.push_back(n_board_in_cam);
    out.views.push_back(vr);
  }
  out.views_used = static_cast<int>(used.size());
  out.views_rejected = static_cast<int>(views.size() - used.size());

  // Step 3. How varied the views are.
  out.coverage = board_coverage(used_corners, params.board.cols, params.board.rows, image_size,
                                params.coverage_grid);
  double variety = 0;
  for (std::size_t a = 0; a < normals.size(); ++a)
    for (std::size_t b = a + 1; b < normals.size(); ++b)
      variety = std::max(variety, std::acos(std::clamp(std::abs(normals[a].dot(normals[b])), 0.0,
                                                       1.0)) * kRadToDeg);
  out.tilt_variety_deg = variety;
  if (out.views_used < params.min_views)
    out.warnings.push_back(fmt::format(
        "too few views: {} used (at least {} recommended); move the board around and tilt it",
        out.views_used, params.min_views));
  if (out.coverage < params.min_coverage)
    out.warnings.push_back(fmt::format(
        "views too alike: the boards cover {:.0f} % of the image (< {:.0f} %); show the board near "
        "the edges and corners too",
        100.0 * out.coverage, 100.0 * params.min_coverage));
  if (out.tilt_variety_deg < params.min_tilt_variety_deg)
    out.warnings.push_back(fmt::format(
        "views too alike: the board normals differ by at most {:.1f} deg (< {:.0f} deg); tilt the "
        "board left/right and up/down by 20-40 deg",
        out.tilt_variety_deg, params.min_tilt_variety_deg));
  return out;
}

}  // namespace alight
