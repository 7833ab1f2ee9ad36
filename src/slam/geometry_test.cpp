// Two-view initialisation, motion-only refinement and bundle adjustment on synthetic geometry
// with known truth.
#include <gtest/gtest.h>

#include <random>

#include "bundle_adjustment.h"
#include "geometry.h"

namespace alight::slam {
namespace {

constexpr double kF = 570.0;

Eigen::Isometry3d pose(const Eigen::Vector3d& rpy_deg, const Eigen::Vector3d& t) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(rpy_deg.z() * M_PI / 180, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(rpy_deg.y() * M_PI / 180, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(rpy_deg.x() * M_PI / 180, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  T.translation() = t;
  return T;
}

std::vector<Eigen::Vector3d> scene_points(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(-2.0, 2.0), uy(-1.0, 1.0), uz(2.0, 5.0);
  std::vector<Eigen::Vector3d> pts(n);
  for (auto& p : pts) p = {ux(rng), uy(rng), uz(rng)};
  return pts;
}

Eigen::Vector2d observe(const Eigen::Isometry3d& T_cam_map, const Eigen::Vector3d& p, double noise_px, std::mt19937& rng) {
  std::normal_distribution<double> n01(0, 1);
  const Eigen::Vector3d pc = T_cam_map * p;
  return pc.head<2>() / pc.z() + noise_px / kF * Eigen::Vector2d(n01(rng), n01(rng));
}

/// The normalised image points of `pts` in view 0 (the map frame) and in view 1 (T_c1_c0), with
/// noise_px of noise, drawn view 0 then view 1 for each point in turn.
std::pair<std::vector<Eigen::Vector2d>, std::vector<Eigen::Vector2d>> observe_two_views(
    const std::vector<Eigen::Vector3d>& pts, const Eigen::Isometry3d& T_c1_c0, double noise_px, std::mt19937& rng) {
  std::vector<Eigen::Vector2d> x0, x1;
  for (const auto& p : pts) {
    x0.push_back(observe(Eigen::Isometry3d::Identity(), p, noise_px, rng));
    x1.push_back(observe(T_c1_c0, p, noise_px, rng));
  }
  return {x0, x1};
}

double angle_deg(const Eigen::Matrix3d& R) { return std::acos(std::clamp((R.trace() - 1) / 2, -1.0, 1.0)) * 180 / M_PI; }

TEST(TwoView, RecoversTheTakeoffClimbGeometry) {
  // GIVEN a camera climbing 0.3 m (camera -y is up) with a small rotation, 0.5 px noise and
  // 10 % gross mismatches
  const auto pts = scene_points(200, 1);
  const Eigen::Isometry3d T_c1_c0 = pose({1.0, -2.0, 0.5}, {0.02, 0.3, -0.05});
  std::mt19937 rng(2);
  auto [x0, x1] = observe_two_views(pts, T_c1_c0, 0.5, rng);
  for (std::size_t i = 0; i < pts.size(); i += 10) x1[i] += Eigen::Vector2d(0.05, -0.03);
  TwoViewParams params;
  params.f_px = kF;
  const Eigen::Vector3d c1_in_c0 = -(T_c1_c0.linear().transpose() * T_c1_c0.translation());
  // WHEN initialising with the navdata hint of the motion direction
  const TwoViewResult r = two_view_initialize(x0, x1, params, c1_in_c0);
  // THEN the relative pose and the points are those of the truth, up to the scale |t|
  ASSERT_TRUE(r.ok) << r.reason;
  EXPECT_LT(angle_deg(r.T_c1_c0.linear() * T_c1_c0.linear().transpose()), 0.3);
  const double t_angle = std::acos(r.T_c1_c0.translation().dot(T_c1_c0.translation().normalized())) * 180 / M_PI;
  EXPECT_LT(t_angle, 3.0);
  const double s = T_c1_c0.translation().norm();
  std::vector<double> rel;
  int outliers_kept = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (!r.points_c0[i]) continue;
    if (i % 10 == 0) ++outliers_kept;
    rel.push_back((s * *r.points_c0[i] - pts[i]).norm() / pts[i].z());
  }
  EXPECT_GT(r.triangulated, 120);
  EXPECT_LE(outliers_kept, 2);
  std::nth_element(rel.begin(), rel.begin() + rel.size() / 2, rel.end());
  EXPECT_LT(rel[rel.size() / 2], 0.05);
  // A hint pointing the other way is refused (e.g. a descent mistaken for a climb).
  EXPECT_FALSE(two_view_initialize(x0, x1, params, Eigen::Vector3d(c1_in_c0.x(), -c1_in_c0.y(), c1_in_c0.z())).ok);
}

TEST(TwoView, TheMeasuredRotationResolvesForwardMotionTowardAWall) {
  // GIVEN a camera flying 0.25 m forward while pitching 3 deg, toward points 3.5-4.5 m deep that
  // fill a narrow view (nearly a plane at one depth: a small rotation and a sideways translation
  // move them alike), 0.7 px of noise
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> ux(-1.6, 1.6), uy(-0.8, 0.8), uz(3.5, 4.5);
  std::vector<Eigen::Vector3d> pts(120);
  for (auto& p : pts) p = {ux(rng), uy(rng), uz(rng)};
  const Eigen::Isometry3d T_c1_c0 = pose({3.0, 0.4, -0.3}, Eigen::Vector3d(0.0, 0.02, -0.25));
  const auto [x0, x1] = observe_two_views(pts, T_c1_c0, 0.7, rng);
  TwoViewParams params;
  params.f_px = kF;
  params.min_parallax_deg = 0.5;
  params.min_points = 30;
  const Eigen::Vector3d c1_in_c0 = -(T_c1_c0.linear().transpose() * T_c1_c0.translation());
  const auto errors = [&](const TwoViewResult& r) {
    const double rot = angle_deg(r.T_c1_c0.linear() * T_c1_c0.linear().transpose());
    const double dir =
        std::acos(std::clamp(r.T_c1_c0.translation().dot(T_c1_c0.translation().normalized()), -1.0, 1.0)) * 180 / M_PI;
    return std::pair{rot, dir};
  };
  const TwoViewResult without = two_view_initialize(x0, x1, params, c1_in_c0);
  ASSERT_TRUE(without.ok) << without.reason;
  const auto [rot_without, dir_without] = errors(without);
  // WHEN initialising with the IMU's rotation under a tight prior
  TwoViewParams tight = params;
  tight.rotation_prior_std_deg = 0.05;
  const TwoViewResult exact = two_view_initialize(x0, x1, tight, c1_in_c0, T_c1_c0.linear());
  // THEN the rotation is the IMU's and the direction of motion follows within a few degrees,
  // where the essential matrix alone errs by about a degree and its direction by far more
  ASSERT_TRUE(exact.ok) << exact.reason;
  const auto [rot_exact, dir_exact] = errors(exact);
  EXPECT_LT(rot_exact, 0.1);
  EXPECT_LT(dir_exact, 3.0);
  EXPECT_GT(dir_without, 8.0) << "the scene is not the near-degenerate case this test is about";
  // AND with the IMU's rotation 0.3 deg off under the default prior, both errors are still below
  // the essential matrix's own
  const Eigen::Matrix3d R_imu = Eigen::AngleAxisd(0.3 * M_PI / 180, Eigen::Vector3d(1, 1, 0).normalized()) * T_c1_c0.linear();
  const TwoViewResult off = two_view_initialize(x0, x1, params, c1_in_c0, R_imu);
  ASSERT_TRUE(off.ok) << off.reason;
  const auto [rot_off, dir_off] = errors(off);
  EXPECT_LT(rot_off, rot_without);
  EXPECT_LT(dir_off, dir_without);
}

TEST(TwoView, PureRotationIsRefused) {
  const auto pts = scene_points(150, 3);
  const Eigen::Isometry3d T = pose({0.0, 4.0, 0.0}, Eigen::Vector3d::Zero());
  std::mt19937 rng(4);
  const auto [x0, x1] = observe_two_views(pts, T, 0.3, rng);
  TwoViewParams params;
  params.f_px = kF;
  EXPECT_FALSE(two_view_initialize(x0, x1, params).ok);
}

TEST(RefinePose, RecoversAPerturbedPoseWithOutliers) {
  const auto pts = scene_points(150, 5);
  const Eigen::Isometry3d truth = pose({2.0, -3.0, 1.0}, {0.1, -0.05, 0.2});
  std::mt19937 rng(6);
  std::vector<Eigen::Vector2d> x;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    x.push_back(observe(truth, pts[i], 0.5, rng));
    if (i % 7 == 0) x.back() += Eigen::Vector2d(0.02, 0.02);  // 11 px off
  }
  const auto r = solve_pnp(pts, x, kF, 2.0, 1.5, 2.5, pose({0, 0, 0}, {0, 0, 0}), 20);
  ASSERT_TRUE(r);
  EXPECT_LT(angle_deg(r->T_cam_map.linear() * truth.linear().transpose()), 0.1);
  EXPECT_LT((r->T_cam_map.translation() - truth.translation()).norm(), 0.005);
  int flagged = 0;
  for (std::size_t i = 0; i < pts.size(); i += 7) flagged += r->inlier[i] ? 0 : 1;
  EXPECT_GE(flagged, 20);
}

TEST(BundleAdjustment, RecoversPerturbedPointsAndPoses) {
  // GIVEN five views along a forward approach, the first two fixed at the truth, the others
  // perturbed by ~3 cm / 1 deg and the points by ~5 cm, 0.5 px noise and 3 % gross outliers
  const auto pts = scene_points(150, 7);
  std::vector<Eigen::Isometry3d> truth;
  for (int k = 0; k < 5; ++k) truth.push_back(pose({0.3 * k, -0.5 * k, 0.2 * k}, {-0.12 * k, 0.08 * k, -0.1 * k}));
  std::mt19937 rng(8);
  std::normal_distribution<double> n01(0, 1);
  BaProblem ba;
  for (int k = 0; k < 5; ++k) {
    Eigen::Isometry3d T = truth[k];
    if (k >= 2) T = pose({n01(rng), n01(rng), n01(rng)}, 0.03 * Eigen::Vector3d(n01(rng), n01(rng), n01(rng))) * T;
    ba.T_cam_map.push_back(T);
    ba.pose_fixed.push_back(k < 2);
  }
  for (const auto& p : pts) ba.points.push_back(p + 0.05 * Eigen::Vector3d(n01(rng), n01(rng), n01(rng)));
  for (int k = 0; k < 5; ++k)
    for (std::size_t i = 0; i < pts.size(); ++i) {
      Eigen::Vector2d x = observe(truth[k], pts[i], 0.5, rng);
      if ((i + k) % 33 == 0) x += Eigen::Vector2d(0.03, -0.02);
      ba.observations.push_back({k, static_cast<int>(i), x});
    }
  BaOptions opt;
  opt.f_px = kF;
  opt.max_iterations = 50;
  // WHEN adjusting
  const BaSummary s = bundle_adjust(ba, opt);
  // THEN poses and points are back at the truth
  ASSERT_TRUE(s.usable);
  EXPECT_LT(s.final_rmse_px, s.initial_rmse_px);
  for (int k = 2; k < 5; ++k) {
    EXPECT_LT((ba.T_cam_map[k].translation() - truth[k].translation()).norm(), 0.01) << k;  // from ~5 cm
    EXPECT_LT(angle_deg(ba.T_cam_map[k].linear() * truth[k].linear().transpose()), 0.15) << k;  // from ~1.7 deg
  }
  std::vector<double> err;
  for (std::size_t i = 0; i < pts.size(); ++i) err.push_back((ba.points[i] - pts[i]).norm());
  std::nth_element(err.begin(), err.begin() + err.size() / 2, err.end());
  // From ~8 cm to the triangulation precision (z^2 sigma / (f b) ~ 2 cm at 3.5 m over 0.7 m).
  EXPECT_LT(err[err.size() / 2], 0.025);
}

}  // namespace
}  // namespace alight::slam

namespace alight::slam {
namespace {
TEST(RefinePose, ConvergesFromAPerturbedGuess) {
  // Distant points (walls 3-5 m ahead): the translation along the optical axis is the weakest
  // direction; Gauss-Newton must still converge to the same pose from any nearby start.
  const auto pts = scene_points(150, 9);
  const Eigen::Isometry3d truth = pose({1.0, -2.0, 0.5}, {0.05, -0.4, 0.3});
  std::mt19937 rng(10);
  std::vector<Eigen::Vector2d> x;
  for (const auto& p : pts) x.push_back(observe(truth, p, 0.3, rng));
  for (double dz : {-0.2, 0.2}) {
    const Eigen::Isometry3d guess = pose({0, 0, 0}, {0, 0, dz}) * truth;
    const PoseRefineResult r = refine_pose(guess, pts, x, kF, 1.5, 2.5);
    EXPECT_LT((r.T_cam_map.translation() - truth.translation()).norm(), 0.003) << dz;
    EXPECT_EQ(r.inliers, 150);
  }
}
}  // namespace
}  // namespace alight::slam
