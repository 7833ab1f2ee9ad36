// The forward camera's tilt from the pad's normal: recovered from noisy sightings with outliers.
#include "alight/estimation/mount_tilt.h"

#include <gtest/gtest.h>

#include <random>

#include "alight/core/rotation.h"

namespace alight {
namespace {

constexpr double kDeg = M_PI / 180.0;

Eigen::Matrix3d small_rotation(const Eigen::Vector3d& v) {
  return v.norm() > 0 ? Eigen::AngleAxisd(v.norm(), v.normalized()).toRotationMatrix()
                      : Eigen::Matrix3d::Identity();
}

struct Sighting {
  Eigen::Vector3d n_cam;
  Eigen::Matrix3d R_world_body;
};

// n sightings of a level pad by the forward camera mounted off its nominal mount by `truth`:
// the attitude random (roll, pitch within 6 deg, any yaw), the normal turned by noise_deg (each
// axis) and, for every tenth, by an outlier of 3-12 deg (a grazing view or a wrong
// disambiguation).
std::vector<Sighting> sightings(const Eigen::Vector3d& truth, int n, double noise_deg,
                                unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  ArdroneMountParams mp;
  mp.front_misalignment_rad = truth;
  const Eigen::Matrix3d R_body_cam = ardrone_mount(CameraId::kFront, mp).T_body_cam.linear();
  std::vector<Sighting> out;
  for (int i = 0; i < n; ++i) {
    Sighting s;
    s.R_world_body = rotation_from_rpy({6 * kDeg * u(rng), 6 * kDeg * u(rng), M_PI * u(rng)});
    const Eigen::Vector3d up_cam =
        R_body_cam.transpose() * s.R_world_body.transpose() * Eigen::Vector3d::UnitZ();
    Eigen::Vector3d err(g(rng), g(rng), g(rng));
    err *= noise_deg * kDeg;
    if (i % 10 == 9) err = err.normalized() * (3.0 + 9.0 * std::abs(u(rng))) * kDeg;
    s.n_cam = small_rotation(err) * up_cam;
    out.push_back(s);
  }
  return out;
}

TEST(MountTilt, RecoversTheForwardCamerasTiltAndRollFromNoisyNormals) {
  const Eigen::Vector3d truth(0.8 * kDeg, 0.0, -0.5 * kDeg);
  const CameraMount nominal = ardrone_mount(CameraId::kFront);
  MountTiltEstimator est;
  const auto data = sightings(truth, 120, 0.7, 3);
  for (size_t i = 0; i < data.size(); ++i) {
    if (static_cast<int>(i) < MountTiltParams{}.min_sightings) {
      EXPECT_FALSE(est.misalignment_rad().has_value()) << i;
      // Without an estimate the mount is the nominal one.
      EXPECT_TRUE(est.corrected(nominal).T_body_cam.isApprox(nominal.T_body_cam));
    }
    est.add(data[i].n_cam, data[i].R_world_body, nominal);
  }
  const auto d = est.misalignment_rad();
  ASSERT_TRUE(d.has_value());
  EXPECT_NEAR(d->x(), truth.x(), 0.15 * kDeg);
  EXPECT_NEAR(d->z(), truth.z(), 0.15 * kDeg);
  EXPECT_EQ(d->y(), 0.0);       // the turn about the vertical is not observable
  EXPECT_GT(est.dropped(), 0);  // the largest outliers
  // The corrected mount predicts the up direction the camera sees, to a fraction of a degree.
  const CameraMount fixed = est.corrected(nominal);
  ArdroneMountParams mp;
  mp.front_misalignment_rad = truth;
  const Eigen::Matrix3d R_true = ardrone_mount(CameraId::kFront, mp).T_body_cam.linear();
  const Eigen::Vector3d up_true = R_true.transpose() * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d up_fixed = fixed.T_body_cam.linear().transpose() * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d up_nominal =
      nominal.T_body_cam.linear().transpose() * Eigen::Vector3d::UnitZ();
  EXPECT_LT(std::acos(std::min(1.0, up_true.dot(up_fixed))), 0.2 * kDeg);
  EXPECT_GT(std::acos(std::min(1.0, up_true.dot(up_nominal))), 0.9 * kDeg);
}

TEST(MountTilt, AnExactMountGivesNoTiltAndAnUnobservableTurnIsNotInvented) {
  const CameraMount nominal = ardrone_mount(CameraId::kFront);
  for (const Eigen::Vector3d& truth :
       std::vector<Eigen::Vector3d>{Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 2 * kDeg, 0)}) {
    MountTiltEstimator est;
    for (const auto& s : sightings(truth, 80, 0.7, 5)) est.add(s.n_cam, s.R_world_body, nominal);
    const auto d = est.misalignment_rad();
    ASSERT_TRUE(d.has_value());
    EXPECT_LT(d->norm(), 0.2 * kDeg) << truth.transpose();
  }
}

TEST(MountTilt, DropsNormalsThatAreNotUnitOrFarFromThePrediction) {
  const CameraMount nominal = ardrone_mount(CameraId::kFront);
  MountTiltEstimator est;
  const Eigen::Matrix3d level = Eigen::Matrix3d::Identity();
  const Eigen::Vector3d up_cam(0, -1, 0);  // level drone: world up is camera -y
  EXPECT_TRUE(est.add(up_cam, level, nominal));
  EXPECT_FALSE(est.add(2.0 * up_cam, level, nominal));
  EXPECT_FALSE(est.add(Eigen::Vector3d::Zero(), level, nominal));
  EXPECT_FALSE(est.add(small_rotation(Eigen::Vector3d(10 * kDeg, 0, 0)) * up_cam, level, nominal));
  EXPECT_FALSE(est.add(-up_cam, level, nominal));
  EXPECT_EQ(est.accepted(), 1);
  EXPECT_EQ(est.dropped(), 4);
  // A tilt beyond max_tilt_deg is not trusted.
  MountTiltParams p;
  p.min_sightings = 1;
  p.max_kept = 1;
  MountTiltEstimator wide(p);
  wide.add(small_rotation(Eigen::Vector3d(5 * kDeg, 0, 0)) * up_cam, level, nominal);
  EXPECT_FALSE(wide.misalignment_rad().has_value());
  EXPECT_NE(MountTiltParams{.min_sightings = 0}.validate(), "");
  EXPECT_EQ(MountTiltParams{}.validate(), "");
}

}  // namespace
}  // namespace alight
