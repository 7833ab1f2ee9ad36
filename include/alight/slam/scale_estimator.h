#pragma once
// The metric scale of a monocular map: the maximum-likelihood closed form of the paper's
// navigation framework (tum_ardrone; shared/ardrone2.md) over pairs of visual displacements p
// (map units, rotated into odom axes) and metric displacements m (metres, from navdata):
//   sII = sP^2 sum|m|^2,  sPP = sI^2 sum|p|^2,  sPI = sI sP sum p.m,
//   lambda = ((sII - sPP) + sign(sPI) sqrt((sII - sPP)^2 + 4 sPI^2)) / (2 sP^2 sum p.m)
// with metric = lambda * visual (lambda in metres per map unit).
//
// Two additions:
//  - per-axis weights: the vertical metric displacement comes from the sonar (cm-accurate), the
//    horizontal one from integrated optical-flow velocities (per-run scale error of ~3 % and a
//    bias), so the horizontal components enter every sum with weight `horizontal_weight`
//    (equivalent to scaling those components of p and m by its square root). A pair whose window
//    saw a sonar jump (a change of the ground below, e.g. the box under the pad) has its vertical
//    component left out (weight 0).
//  - outliers: pairs whose weighted residual |m - lambda p| is beyond `outlier_k` robust standard
//    deviations (and beyond the metric noise floor) are rejected and lambda is re-estimated, a
//    few rounds.
//  - recency: a monocular map's scale drifts as it grows (measured on the simulator's wide
//    flights: 10-12 % between a map initialised on the altitude scan and the approach that
//    follows), so a pair ending dt seconds before the newest one enters every sum with the weight
//    exp(-dt / recency_tau_s): the estimate is the scale of the map where the camera is now.
//    Pairs whose weight fell below 1e-3 are dropped.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "alight/core/time.h"

namespace alight::slam {

struct ScaleParams {
  double sigma_visual = 0.01;     ///< sigma_P: noise of a visual displacement (map units ~ m)
  double sigma_metric = 0.006;    ///< sigma_I: noise of a vertical metric displacement (two smoothed sonar heights), metres
  double horizontal_weight = 0.1; ///< weight of the flow-based horizontal components (0..1)
  /// Weight of every component of a landpad pair (ScalePair::from_landpad): its metric side is
  /// the camera's displacement measured from the pad's conic pose in the two frames, a few mm
  /// whatever the direction ((sigma_metric / 3 mm)^2).
  double landpad_weight = 4.0;
  /// With at least this many landpad pairs stored, the flow-based horizontal components weigh 0
  /// (0: never): the pad is a metric reference on every axis without the flow's scale error.
  int landpad_min_pairs = 3;
  double window_s = 0.5;          ///< a pair spans this much time
  /// A landpad pair spans at least this much time (its metric side is mm-accurate, and the map
  /// often starts only shortly before the pad leaves the view).
  double landpad_window_s = 0.2;
  double sonar_half_window_s = 0.15; ///< sonar heights are line-fitted over +- this (noise down)
  double min_metric_m = 0.03;     ///< pairs with less (weighted) motion carry no information
  double outlier_k = 3.0;         ///< rejection threshold, robust standard deviations
  double residual_floor_m = 0.02; ///< residuals below this are never outliers
  int rounds = 5;                 ///< re-estimation rounds
  int min_pairs = 2;              ///< fewer pairs: no estimate
  int max_pairs = 600;            ///< oldest pairs are dropped beyond this
  /// Time constant of the recency weight exp(-dt / tau) (seconds, dt: age of a pair relative to
  /// the newest one); 0: every pair weighs the same (one scale for the whole map). Off by default:
  /// measured neutral (eval land --envelope wide --runs 10 --seed 1001: 6.65 cm approach error
  /// with 5 s, 6.69 cm without; the local scale error of alight slam on wide seeds 1001-1005 and
  /// paper seeds 1-3 within +-0.8 points), and it costs the `metric` status at the end of slow
  /// flights (old pairs fade).
  double recency_tau_s = 0.0;
  /// Floor pairs (not in the paper's framework; MonocularSlam): the camera's height above the
  /// floor in the map (the densest level of map points below the camera, along gravity) against
  /// its metric height (sonar, floor-referenced odom), one pair every floor_interval_s; they hold
  /// wherever the forward camera sees the floor, also once the pad has left the view. Off by
  /// default (0): `alight eval land --runs 12 --envelope wide --seed 1001 --no-baseline` took the
  /// navigation error from 2.8 to 1.9-2.2 cm, but `--envelope far --runs 10 --seed 11` from 2.3
  /// to 3.8 cm (the SLAM's scale 2.8 % off as fused): in the hall the map's floor comes out 2-6 %
  /// too close to the camera (the sonar is right; fitting the floor's tilt too did not help), for
  /// a reason not yet understood (features sliding along the planks' edges?).
  double floor_interval_s = 0.0;
  double floor_weight = 0.25;       ///< of a floor pair (one map level serves many pairs)
  int floor_min_points = 20;        ///< map points at the floor's level (within floor_band_rel)
  int floor_min_observations = 3;   ///< keyframes that saw a point for it to count
  int floor_recent_keyframes = 3;   ///< ... one of them among the newest this many
  double floor_band_rel = 0.03;     ///< the level's half width, relative to the camera's height
  double floor_min_height_m = 0.3;  ///< lower, the floor is seen too grazing to place it
  std::string validate() const;
};

/// One pair of displacements over the same time window.
struct ScalePair {
  TimeNs t0_ns = 0, t1_ns = 0;
  Eigen::Vector3d visual = Eigen::Vector3d::Zero();  ///< map units, odom axes
  Eigen::Vector3d metric = Eigen::Vector3d::Zero();  ///< metres, odom axes
  bool vertical_valid = true;  ///< false if the sonar saw the ground change in the window
  /// The metric side is from the landpad (MonocularSlam::add_landpad_observation), both sides in
  /// the first camera's axes: every axis weighs landpad_weight.
  bool from_landpad = false;
  /// The pair is a floor pair (ScaleParams::floor_interval_s): the camera's height, not a
  /// displacement, on the vertical axis.
  bool from_floor = false;
  /// Weight of this pair relative to others of its kind (a landpad pair whose visual side is a
  /// relocalised pose, not a tracked one, is noisier).
  double weight = 1.0;
};

class ScaleEstimator {
 public:
  explicit ScaleEstimator(ScaleParams params = {});

  /// Adds a pair and re-estimates. Returns false if the pair carries no information.
  bool add(const ScalePair& pair);
  void clear();

  bool valid() const { return valid_; }
  double scale() const { return scale_; }      ///< metres per map unit
  double rel_std() const { return rel_std_; }  ///< relative standard deviation of scale()
  int pairs() const { return static_cast<int>(pairs_.size()); }
  int inliers() const { return inliers_; }
  int rejected() const { return pairs() - inliers_; }
  int landpad_inliers() const { return landpad_inliers_; }  ///< of inliers(), from the landpad
  int floor_inliers() const { return floor_inliers_; }      ///< of inliers(), floor pairs
  const ScaleParams& params() const { return params_; }

  /// The closed form over weighted pairs (no outlier rejection); nullopt-like NaN if undefined.
  static double closed_form(const std::vector<ScalePair>& pairs, const std::vector<bool>& use,
                            const ScaleParams& params);
  /// The same with a weight per pair (e.g. the recency weight) multiplying its per-axis weights.
  static double closed_form(const std::vector<ScalePair>& pairs, const std::vector<bool>& use,
                            const std::vector<double>& pair_weight, const ScaleParams& params);
  /// Recency weight of each stored pair (1 for all when recency_tau_s is 0).
  std::vector<double> recency_weights() const;

 private:
  void estimate();

  ScaleParams params_;
  std::vector<ScalePair> pairs_;
  bool valid_ = false;
  double scale_ = 1.0, rel_std_ = 1.0;
  int inliers_ = 0, landpad_inliers_ = 0, floor_inliers_ = 0;
};

}  // namespace alight::slam
