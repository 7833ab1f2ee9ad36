#pragma once
// Dead reckoning from navdata alone, in the estimator's odom frame (estimation/ekf.h: z up,
// origin where it started, yaw 0 along the first heading; metres): the horizontal position
// integrates the optical-flow body velocities rotated by the navdata attitude, the height is the
// sonar range plus the height of the ground below, which changes by steps (the box under the
// pad) detected against the integrated vertical velocity.
//
// Used by the SLAM as the metric side of its scale estimator and its initialisation hint, and by
// `alight slam` as the prior anchored at the known start.

#include <Eigen/Geometry>
#include <deque>
#include <optional>
#include <string>

#include "alight/core/rotation.h"
#include "alight/core/time.h"
#include "alight/drone/messages.h"

namespace alight::slam {

struct NavdataOdometryParams {
  double sonar_jump_m = 0.07;     ///< a sonar step this much beyond the integrated vz: ground change
  double sonar_min_valid_m = 0.17;///< readings below this are the sonar's floor, not a range
  double history_s = 5.0;         ///< samples kept for at() queries
  std::string validate() const;
};

struct OdometrySample {
  TimeNs t_ns = 0;
  Eigen::Vector3d p_odom_m = Eigen::Vector3d::Zero();  ///< body centre
  EulerRpy attitude_rad;                               ///< yaw relative to the first sample
  int ground_jumps = 0;  ///< sonar ground changes detected so far
  bool sonar_valid = false;  ///< the height is from a sonar reading (not only integrated)
  Eigen::Isometry3d T_odom_body() const;
};

class NavdataOdometry {
 public:
  explicit NavdataOdometry(NavdataOdometryParams params = {});
  /// Messages in capture order (arrival order is fine: older ones are ignored).
  void add(const NavdataMessage& m);
  bool started() const { return started_; }
  const OdometrySample& latest() const { return latest_; }
  /// The state at t, interpolated between samples (held at the ends); nullopt before start.
  std::optional<OdometrySample> at(TimeNs t_ns) const;
  /// The attitude at t averaged over the samples within +- half_window_s (the yaw through its
  /// differences from the sample nearest t): a symmetric window leaves a steady turn unbiased and
  /// averages the per-sample noise out. At(t)'s attitude if the window holds no sample on either
  /// side of t; nullopt before start.
  std::optional<EulerRpy> smoothed_attitude(TimeNs t_ns, double half_window_s) const;
  /// The body height at t from a straight line fitted to the sonar heights (range plus the
  /// ground below) within t +- half_window_s: the sonar's noise averaged, for the scale
  /// estimator. nullopt unless there are valid readings on both sides of t (>= 2 each) and no
  /// ground change was detected in the window.
  std::optional<double> smoothed_height(TimeNs t_ns, double half_window_s) const;
  /// Capture time of the newest sonar reading (0 before any).
  TimeNs last_sonar_ns() const { return heights_.empty() ? 0 : heights_.back().t_ns; }
  void reset();

 private:
  NavdataOdometryParams params_;
  bool started_ = false;
  double yaw0_rad_ = 0.0;
  double ground_offset_m_ = 0.0;
  std::optional<double> last_sonar_m_;
  double z_at_last_sonar_m_ = 0.0;
  OdometrySample latest_;
  std::deque<OdometrySample> history_;
  struct Height {
    TimeNs t_ns;
    double z_m;      ///< range + ground offset
    int ground_jumps;
    bool valid;      ///< false: the sonar read its floor
  };
  std::deque<Height> heights_;
};

}  // namespace alight::slam
