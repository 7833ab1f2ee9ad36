#pragma once
// Chessboard camera calibration (OpenCV: findChessboardCorners + cornerSubPix, calibrateCamera)
// into the plumb_bob model of camera_model.h (k1 k2 p1 p2 k3), with the checks a person holding
// a board needs: the RMS reprojection error, per-view errors, outlier views rejected, and
// warnings when the views are too few or too alike.
//
// "Too alike" has two measures, both over the views used:
// - coverage: the image is divided into a coverage_grid x coverage_grid grid of cells; a cell is
//   covered when its centre lies inside the board's outline (the quadrilateral of the outer
//   inner-corners) in at least one view. Distortion is observed only where corners were seen,
//   and it is largest at the image's edges, so coverage below min_coverage (default 0.5: half
//   the cells) warns.
// - tilt variety: the largest angle between the board normals of two views (from the poses
//   calibrateCamera estimates). Boards that are all parallel to each other leave the focal
//   length entangled with the distance (Zhang 2000 needs non-parallel views); below
//   min_tilt_variety_deg (default 20 deg) warns.

#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "alight/camera/camera_model.h"
#include "alight/core/result.h"

namespace alight {

struct ChessboardParams {
  int cols = 0;          ///< inner corners along a row (squares per row - 1)
  int rows = 0;          ///< inner corners along a column
  double square_m = 0;   ///< side of one square, metres
  std::string validate() const;
};

/// Parses "COLSxROWS" (inner corners, e.g. "9x6").
Result<std::pair<int, int>> parse_board_size(const std::string& s);

/// The board's inner corners in an 8-bit grey (or BGR) image, refined to sub-pixel accuracy,
/// row by row in OpenCV's order; nullopt when the whole board is not found.
std::optional<std::vector<cv::Point2f>> find_chessboard(const cv::Mat& image,
                                                        const ChessboardParams& board);

struct CalibrationParams {
  ChessboardParams board;
  bool fix_k3 = false;           ///< estimate k1 k2 p1 p2 only (k3 = 0), as ROS does by default
  int min_views = 10;            ///< fewer views used: warning
  int coverage_grid = 10;        ///< cells per image side for the coverage measure
  double min_coverage = 0.5;     ///< fraction of covered cells below which to warn
  double min_tilt_variety_deg = 20.0;
  /// A view is rejected (and the calibration redone) when its RMS error exceeds both
  /// outlier_factor x the median view error and outlier_min_px.
  double outlier_factor = 3.0;
  double outlier_min_px = 1.0;
  std::string validate() const;
};

struct CalibrationView {
  std::string name;                  ///< file name or frame, for the report
  std::vector<cv::Point2f> corners;  ///< detected (distorted) pixels
};

struct CalibrationViewResult {
  std::string name;
  bool used = false;     ///< false: rejected as an outlier
  double rms_px = 0.0;   ///< RMS reprojection error of this view (final model)
  double tilt_deg = 0.0; ///< angle between the board normal and the optical axis
  double distance_m = 0.0;
};

struct CalibrationResult {
  CameraInfo camera;
  double rms_px = 0.0;  ///< over every corner of the used views
  std::vector<CalibrationViewResult> views;
  int views_used = 0;
  int views_rejected = 0;  ///< outliers (views without a board never get here)
  double coverage = 0.0;   ///< see the header comment
  double tilt_variety_deg = 0.0;
  std::vector<std::string> warnings;  ///< too few views, poor coverage, little tilt variety
};

/// Calibrates from detected corners. image_size: the images' size (all the same). Errors: fewer
/// than 3 views, a view with the wrong number of corners, invalid parameters, OpenCV failing.
Result<CalibrationResult> calibrate_chessboard(const std::vector<CalibrationView>& views,
                                               cv::Size image_size, const CalibrationParams& params,
                                               const std::string& camera_name = "camera");

/// The coverage measure (fraction of grid cells inside a board outline in some view).
double board_coverage(const std::vector<std::vector<cv::Point2f>>& views, int cols, int rows,
                      cv::Size image_size, int grid);

}  // namespace alight
