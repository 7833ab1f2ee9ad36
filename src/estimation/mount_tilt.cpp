#include "alight/estimation/mount_tilt.h"

#include <algorithm>
#include <cmath>

namespace alight {

namespace {
constexpr double kDegToRad = M_PI / 180.0;

double median_of(std::vector<double> v) {
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid), v.end());
  if (v.size() % 2 == 1) return v[mid];
  const double hi = v[mid];
  return 0.5 * (hi + *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid)));
}
}  // namespace

std::string MountTiltParams::validate() const {
  if (min_sightings < 1) return "min_sightings must be at least 1";
  if (!(max_deviation_deg > 0 && max_deviation_deg < 45))
    return "max_deviation_deg must be in (0, 45)";
  if (!(max_tilt_deg > 0 && max_tilt_deg < 45)) return "max_tilt_deg must be in (0, 45)";
  if (max_kept < min_sightings) return "max_kept must be at least min_sightings";
  return {};
}

MountTiltEstimator::MountTiltEstimator(MountTiltParams params) : params_(params) {}

bool MountTiltEstimator::add(const Eigen::Vector3d& normal_cam, const Eigen::Matrix3d& R_world_body,
                             const CameraMount& nominal) {
  const double len = normal_cam.norm();
  if (!(std::fabs(len - 1.0) < 1e-3)) {
    ++dropped_;
    return false;
  }
  // u0: world up in the nominal camera frame.
  const Eigen::Vector3d u0 =
      nominal.T_body_cam.linear().transpose() * R_world_body.transpose() * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d n = normal_cam / len;
  if (!(std::acos(std::clamp(n.dot(u0), -1.0, 1.0)) < params_.max_deviation_deg * kDegToRad)) {
    ++dropped_;
    return false;
  }
  // n - u0 = u0 x d (small d). Solve for (d_x, d_z) with d_y = 0 by least squares on the
  // three components: u0 x d = (u0_y d_z, u0_z d_x - u0_x d_z, -u0_y d_x).
  const Eigen::Vector3d r = n - u0;
  Eigen::Matrix<double, 3, 2> A;
  A << 0.0, u0.y(),     //
      u0.z(), -u0.x(),  //
      -u0.y(), 0.0;
  const Eigen::Vector2d d = (A.transpose() * A).ldlt().solve(A.transpose() * r);
  if (static_cast<int>(tilt_.size()) < params_.max_kept) {
    tilt_.push_back(d.x());
    roll_.push_back(d.y());
  } else {
    tilt_[next_] = d.x();
    roll_[next_] = d.y();
    next_ = (next_ + 1) % tilt_.size();
  }
  ++accepted_;
  return true;
}

std::optional<Eigen::Vector3d> MountTiltEstimator::misalignment_rad() const {
  if (accepted_ < params_.min_sightings) return std::nullopt;
  const Eigen::Vector3d d(median_of(tilt_), 0.0, median_of(roll_));
  if (!(d.norm() < params_.max_tilt_deg * kDegToRad)) return std::nullopt;
  return d;
}

CameraMount MountTiltEstimator::corrected(const CameraMount& nominal) const {
  CameraMount m = nominal;
  if (const auto d = misalignment_rad(); d && d->norm() > 0)
    m.T_body_cam.linear() = nominal.T_body_cam.linear() *
                            Eigen::AngleAxisd(d->norm(), d->normalized()).toRotationMatrix();
  return m;
}

}  // namespace alight
