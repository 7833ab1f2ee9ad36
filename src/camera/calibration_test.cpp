// Chessboard calibration on views rendered through a known camera with known distortion: every
// output pixel (2x2 sub-samples) is traced back through the plumb_bob model onto the board
// plane, so the images carry exactly the truth's distortion. The recovered intrinsics must match
// the truth; too few and too alike views must warn.
#include "alight/camera/calibration.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

namespace alight {
namespace {

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

CameraInfo truth_camera() {
  CameraInfo c;
  c.camera_name = "truth";
  c.width = 640;
  c.height = 480;
  c.fx = 521.3;
  c.fy = 517.9;
  c.cx = 323.4;
  c.cy = 236.2;
  c.dist = {-0.29, 0.095, 0.0012, -0.0009, 0.0};
  return c;
}

ChessboardParams board() { return {9, 6, 0.025}; }

struct BoardPose {
  Eigen::Matrix3d R_cam_board;
  Eigen::Vector3d t_cam_board;  ///< the board's first inner corner in the camera frame, m
};

// The board's centre placed along the ray through normalised image point (u, v) at distance
// d_m, tilted by (ax, ay) about the camera's x and y axes and turned by az about its normal.
BoardPose pose(double u, double v, double d_m, double ax_deg, double ay_deg, double az_deg) {
  const ChessboardParams b = board();
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(ay_deg * kDegToRad, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(ax_deg * kDegToRad, Eigen::Vector3d::UnitX()) *
                             Eigen::AngleAxisd(az_deg * kDegToRad, Eigen::Vector3d::UnitZ()))
                                .toRotationMatrix();
  const Eigen::Vector3d centre_board(0.5 * (b.cols - 1) * b.square_m,
                                     0.5 * (b.rows - 1) * b.square_m, 0.0);
  const Eigen::Vector3d centre_cam = d_m * Eigen::Vector3d(u, v, 1.0).normalized();
  return {R, centre_cam - R * centre_board};
}

// Undistorted normalised coordinates of every sub-sample of every pixel (shared by all views).
struct RayTable {
  static constexpr int kSub = 2;
  std::vector<Eigen::Vector2d> xn;
  explicit RayTable(const CameraInfo& cam) {
    xn.reserve(static_cast<std::size_t>(cam.width * cam.height * kSub * kSub));
    for (int y = 0; y < cam.height; ++y)
      for (int x = 0; x < cam.width; ++x)
        for (int sy = 0; sy < kSub; ++sy)
          for (int sx = 0; sx < kSub; ++sx) {
            const Eigen::Vector2d px(x + (sx + 0.5) / kSub - 0.5, y + (sy + 0.5) / kSub - 0.5);
            xn.push_back(cam.pixel_to_normalized(px));
          }
  }
};

// White board with a one-square margin on a mid-grey background; noise sigma 1.5 grey levels.
cv::Mat render(const CameraInfo& cam, const RayTable& rays, const BoardPose& p, unsigned seed) {
  const ChessboardParams b = board();
  // Plane-to-normalised-image homography [r1 r2 t], inverted.
  Eigen::Matrix3d H;
  H.col(0) = p.R_cam_board.col(0);
  H.col(1) = p.R_cam_board.col(1);
  H.col(2) = p.t_cam_board;
  const Eigen::Matrix3d Hinv = H.inverse();
  const double s = b.square_m;
  cv::Mat img(cam.height, cam.width, CV_8UC1);
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.5);
  std::size_t k = 0;
  constexpr int kN = RayTable::kSub * RayTable::kSub;
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      double sum = 0;
      for (int i = 0; i < kN; ++i, ++k) {
        const Eigen::Vector3d q = Hinv * Eigen::Vector3d(rays.xn[k].x(), rays.xn[k].y(), 1.0);
        double value = 110.0;  // background
        if (q.z() > 0) {
          const double bu = q.x() / q.z(), bv = q.y() / q.z();
          const bool on_squares = bu >= -s && bu <= b.cols * s && bv >= -s && bv <= b.rows * s;
          const bool on_board =
              bu >= -2 * s && bu <= (b.cols + 1) * s && bv >= -2 * s && bv <= (b.rows + 1) * s;
          if (on_squares) {
            const long i_u = static_cast<long>(std::floor(bu / s));
            const long i_v = static_cast<long>(std::floor(bv / s));
            value = ((i_u + i_v) % 2 == 0) ? 25.0 : 230.0;
          } else if (on_board) {
            value = 230.0;
          }
        }
        sum += value;
      }
      img.at<std::uint8_t>(y, x) = cv::saturate_cast<std::uint8_t>(sum / kN + noise(rng));
    }
  return img;
}

// Views spread over the image and tilted in varied directions, as a careful person would take.
std::vector<BoardPose> varied_poses() {
  return {
      pose(0.0, 0.0, 0.42, 0, 0, 0),       pose(-0.28, -0.2, 0.45, 20, -25, 5),
      pose(0.28, -0.2, 0.45, 25, 20, -5),  pose(-0.28, 0.2, 0.45, -20, -25, 8),
      pose(0.28, 0.2, 0.45, -25, 25, -8),  pose(0.0, -0.24, 0.5, 35, 0, 0),
      pose(0.0, 0.24, 0.5, -35, 0, 3),     pose(-0.32, 0.0, 0.5, 0, -35, 0),
      pose(0.32, 0.0, 0.5, 0, 35, -3),     pose(0.1, 0.05, 0.38, 10, 15, 30),
      pose(-0.1, -0.05, 0.4, -15, 10, -25), pose(0.18, -0.1, 0.55, 30, -30, 10),
  };
}

std::vector<CalibrationView> detect_all(const std::vector<BoardPose>& poses, int* not_found) {
  const CameraInfo cam = truth_camera();
  static const RayTable rays(cam);
  std::vector<CalibrationView> views;
  *not_found = 0;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const cv::Mat img = render(cam, rays, poses[i], static_cast<unsigned>(i + 1));
    auto corners = find_chessboard(img, board());
    if (!corners) {
      ++*not_found;
      continue;
    }
    views.push_back({"view" + std::to_string(i), std::move(*corners)});
  }
  return views;
}

TEST(Calibration, RecoversTheIntrinsicsAndDistortionOfRenderedViews) {
  int not_found = 0;
  const auto views = detect_all(varied_poses(), &not_found);
  EXPECT_EQ(not_found, 0);
  ASSERT_GE(views.size(), 10u);
  CalibrationParams p;
  p.board = board();
  auto r = calibrate_chessboard(views, cv::Size(640, 480), p, "front");
  ASSERT_TRUE(r.ok()) << r.error();
  const CameraInfo t = truth_camera();
  const CameraInfo& c = r->camera;
  EXPECT_EQ(c.camera_name, "front");
  EXPECT_EQ(c.width, 640);
  EXPECT_EQ(c.height, 480);
  EXPECT_NEAR(c.fx, t.fx, 0.003 * t.fx);  // measured: 0.16 %
  EXPECT_NEAR(c.fy, t.fy, 0.003 * t.fy);
  EXPECT_NEAR(c.cx, t.cx, 1.5);  // measured: 0.8 px (the least well determined parameters)
  EXPECT_NEAR(c.cy, t.cy, 1.5);  // measured: 0.1 px
  EXPECT_NEAR(c.dist[0], t.dist[0], 0.01);  // measured: 0.002
  EXPECT_NEAR(c.dist[1], t.dist[1], 0.03);
  EXPECT_LT(r->rms_px, 0.2);
  EXPECT_EQ(r->views_used, static_cast<int>(views.size()));
  EXPECT_EQ(r->views_rejected, 0);
  EXPECT_TRUE(r->warnings.empty()) << r->warnings.front();
  EXPECT_GT(r->coverage, 0.5);
  EXPECT_GT(r->tilt_variety_deg, 40.0);
  for (const auto& v : r->views) EXPECT_LT(v.rms_px, 0.3) << v.name;
}

TEST(Calibration, AViewWithShiftedCornersIsRejectedAsAnOutlier) {
  int not_found = 0;
  auto views = detect_all(varied_poses(), &not_found);
  ASSERT_GE(views.size(), 10u);
  for (std::size_t k = 0; k < views[3].corners.size(); ++k)  // a mislabelled detection
    views[3].corners[k].x += 1.5f * static_cast<float>(k % 7);
  CalibrationParams p;
  p.board = board();
  auto r = calibrate_chessboard(views, cv::Size(640, 480), p);
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_EQ(r->views_rejected, 1);
  EXPECT_FALSE(r->views[3].used);
  EXPECT_GT(r->views[3].rms_px, 1.0);
  EXPECT_NEAR(r->camera.fx, truth_camera().fx, 0.005 * truth_camera().fx);
}

TEST(Calibration, TooFewAndTooAlikeViewsWarn) {
  // Five views, all nearly fronto-parallel and near the centre.
  std::vector<BoardPose> alike = {pose(0.0, 0.0, 0.45, 0, 0, 0), pose(0.02, 0.0, 0.46, 2, 1, 0),
                                  pose(-0.02, 0.01, 0.45, -1, 2, 1),
                                  pose(0.0, -0.02, 0.47, 1, -2, 0), pose(0.01, 0.02, 0.44, -2, 0, -1)};
  int not_found = 0;
  const auto views = detect_all(alike, &not_found);
  ASSERT_EQ(views.size(), 5u);
  CalibrationParams p;
  p.board = board();
  auto r = calibrate_chessboard(views, cv::Size(640, 480), p);
  ASSERT_TRUE(r.ok()) << r.error();
  std::string all;
  for (const auto& w : r->warnings) all += w + "\n";
  EXPECT_NE(all.find("too few views: 5"), std::string::npos) << all;
  EXPECT_NE(all.find("cover"), std::string::npos) << all;
  EXPECT_NE(all.find("normals differ"), std::string::npos) << all;
  EXPECT_LT(r->tilt_variety_deg, 10.0);
  EXPECT_LT(r->coverage, 0.5);
}

TEST(Calibration, BadInputIsAnError) {
  CalibrationParams p;
  p.board = board();
  EXPECT_FALSE(calibrate_chessboard({}, cv::Size(640, 480), p).ok());  // no views
  std::vector<CalibrationView> wrong(3, CalibrationView{"v", std::vector<cv::Point2f>(10)});
  EXPECT_FALSE(calibrate_chessboard(wrong, cv::Size(640, 480), p).ok());
  p.board.square_m = 0;
  EXPECT_FALSE(calibrate_chessboard({}, cv::Size(640, 480), p).ok());
  EXPECT_FALSE(parse_board_size("9").ok());
  EXPECT_FALSE(parse_board_size("9x").ok());
  EXPECT_FALSE(parse_board_size("1x6").ok());
  EXPECT_EQ(parse_board_size("9x6").value(), (std::pair<int, int>{9, 6}));
  // No board in a blank image, an empty image or a float image: not found, no crash.
  EXPECT_FALSE(find_chessboard(cv::Mat(480, 640, CV_8UC1, cv::Scalar(128)), board()).has_value());
  EXPECT_FALSE(find_chessboard(cv::Mat(), board()).has_value());
  EXPECT_FALSE(find_chessboard(cv::Mat(10, 10, CV_32FC1, cv::Scalar(0)), board()).has_value());
}

TEST(Calibration, CoverageCountsCellsInsideBoardOutlines) {
  // One board outline covering the left half of a 100x100 image exactly.
  std::vector<cv::Point2f> v = {{0, 0}, {50, 0}, {0, 100}, {50, 100}};  // 2x2 corners
  EXPECT_NEAR(board_coverage({v}, 2, 2, cv::Size(100, 100), 10), 0.5, 1e-9);
  EXPECT_NEAR(board_coverage({}, 2, 2, cv::Size(100, 100), 10), 0.0, 1e-9);
}

}  // namespace
}  // namespace alight
