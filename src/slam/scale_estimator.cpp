#include "alight/slam/scale_estimator.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "alight/core/stats.h"

namespace alight::slam {

std::string ScaleParams::validate() const {
  if (!(sigma_visual > 0) || !(sigma_metric > 0)) return "scale: sigmas must be positive";
  if (!(horizontal_weight >= 0 && horizontal_weight <= 1)) return "scale: horizontal_weight must be in [0, 1]";
  if (!(landpad_weight >= 0 && landpad_weight <= 100)) return "scale: landpad_weight must be in [0, 100]";
  if (!(window_s > 0) || !(landpad_window_s > 0)) return "scale: window_s and landpad_window_s must be positive";
  if (!(outlier_k > 0)) return "scale: outlier_k must be positive";
  if (min_pairs < 1 || max_pairs < min_pairs) return "scale: need 1 <= min_pairs <= max_pairs";
  if (rounds < 1) return "scale: rounds must be >= 1";
  if (!(recency_tau_s >= 0)) return "scale: recency_tau_s must be >= 0";
  if (!(floor_interval_s >= 0) || !(floor_weight >= 0))
    return "scale: floor_interval_s and floor_weight must be >= 0";
  if (floor_min_points < 3) return "scale: floor_min_points must be >= 3";
  if (floor_min_observations < 2) return "scale: floor_min_observations must be >= 2";
  if (floor_recent_keyframes < 1) return "scale: floor_recent_keyframes must be >= 1";
  if (!(floor_band_rel > 0 && floor_band_rel < 0.5))
    return "scale: floor_band_rel must be in (0, 0.5)";
  if (!(floor_min_height_m > 0)) return "scale: floor_min_height_m must be positive";
  return {};
}

namespace {

Eigen::Vector3d weights(const ScalePair& p, const ScaleParams& params) {
  if (p.from_landpad) return Eigen::Vector3d::Constant(params.landpad_weight * p.weight);
  return Eigen::Vector3d(params.horizontal_weight, params.horizontal_weight, p.vertical_valid ? 1.0 : 0.0) * p.weight;
}

double weighted_residual(const ScalePair& p, double lambda, const ScaleParams& params) {
  const Eigen::Vector3d r = p.metric - lambda * p.visual;
  return std::sqrt(r.cwiseProduct(r).dot(weights(p, params)));
}

/// The value below which half the total weight lies (weights > 0); NaN if empty.
double weighted_median(std::vector<std::pair<double, double>> value_weight) {
  if (value_weight.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(value_weight.begin(), value_weight.end());
  double total = 0;
  for (const auto& [v, w] : value_weight) total += w;
  double acc = 0;
  for (const auto& [v, w] : value_weight) {
    acc += w;
    if (acc >= 0.5 * total) return v;
  }
  return value_weight.back().first;
}

constexpr double kMinRecencyWeight = 1e-3;  ///< pairs weighing less are dropped

}  // namespace

ScaleEstimator::ScaleEstimator(ScaleParams params) : params_(params) {}

void ScaleEstimator::clear() {
  pairs_.clear();
  valid_ = false;
  scale_ = 1.0;
  rel_std_ = 1.0;
  inliers_ = landpad_inliers_ = floor_inliers_ = 0;
}

double ScaleEstimator::closed_form(const std::vector<ScalePair>& pairs, const std::vector<bool>& use,
                                   const ScaleParams& params) {
  return closed_form(pairs, use, std::vector<double>(pairs.size(), 1.0), params);
}

std::vector<double> ScaleEstimator::recency_weights() const {
  std::vector<double> r(pairs_.size(), 1.0);
  if (params_.recency_tau_s <= 0 || pairs_.empty()) return r;
  TimeNs newest = pairs_.front().t1_ns;
  for (const auto& p : pairs_) newest = std::max(newest, p.t1_ns);
  for (std::size_t i = 0; i < pairs_.size(); ++i)
    r[i] = std::exp(-ns_to_s(newest - pairs_[i].t1_ns) / params_.recency_tau_s);
  return r;
}

double ScaleEstimator::closed_form(const std::vector<ScalePair>& pairs, const std::vector<bool>& use,
                                   const std::vector<double>& pair_weight, const ScaleParams& params) {
  // The ML closed form (shared/ardrone2.md), each sum weighted per axis and per pair.
  double mm = 0, pp = 0, pm = 0;
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    if (!use[i]) continue;
    const Eigen::Vector3d w = pair_weight[i] * weights(pairs[i], params);
    mm += pairs[i].metric.cwiseProduct(pairs[i].metric).dot(w);
    pp += pairs[i].visual.cwiseProduct(pairs[i].visual).dot(w);
    pm += pairs[i].visual.cwiseProduct(pairs[i].metric).dot(w);
  }
  const double sP = params.sigma_visual, sI = params.sigma_metric;
  const double sII = sP * sP * mm, sPP = sI * sI * pp, sPI = sI * sP * pm;
  if (std::abs(pm) < 1e-12) return std::numeric_limits<double>::quiet_NaN();
  const double d = sII - sPP;
  return (d + std::copysign(std::sqrt(d * d + 4.0 * sPI * sPI), sPI)) / (2.0 * sP * sP * pm);
}

bool ScaleEstimator::add(const ScalePair& pair) {
  const Eigen::Vector3d w = weights(pair, params_);
  if (std::sqrt(pair.metric.cwiseProduct(pair.metric).dot(w)) < params_.min_metric_m) return false;
  if (!pair.visual.allFinite() || !pair.metric.allFinite()) return false;
  pairs_.push_back(pair);
  if (static_cast<int>(pairs_.size()) > params_.max_pairs) pairs_.erase(pairs_.begin());
  if (params_.recency_tau_s > 0) {
    const std::vector<double> r = recency_weights();
    std::vector<ScalePair> kept;
    for (std::size_t i = 0; i < pairs_.size(); ++i)
      if (r[i] >= kMinRecencyWeight) kept.push_back(pairs_[i]);
    pairs_.swap(kept);
  }
  estimate();
  return true;
}

void ScaleEstimator::estimate() {
  const std::size_t n = pairs_.size();
  // With enough landpad pairs every axis has a metric reference that is not the flow: the flow's
  // horizontal components are left out then (its per-flight scale error is systematic: more
  // pairs do not average it out, they only pull the scale toward it).
  ScaleParams q = params_;
  const auto landpad_pairs = std::count_if(pairs_.begin(), pairs_.end(), [](const ScalePair& p) { return p.from_landpad; });
  if (params_.landpad_min_pairs > 0 && landpad_pairs >= params_.landpad_min_pairs) q.horizontal_weight = 0.0;
  if (static_cast<int>(n) < q.min_pairs) {
    valid_ = false;
    return;
  }
  const std::vector<double> rw = recency_weights();
  // Robust start: the (recency-weighted) median of the per-pair least-squares ratios
  // (p.m / p.p, axis-weighted).
  std::vector<std::pair<double, double>> ratios;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d w = weights(pairs_[i], q);
    const double pp = pairs_[i].visual.cwiseProduct(pairs_[i].visual).dot(w);
    if (pp > 1e-12) ratios.emplace_back(pairs_[i].visual.cwiseProduct(pairs_[i].metric).dot(w) / pp, rw[i]);
  }
  std::vector<bool> use(n, false);
  double lambda = weighted_median(ratios);
  if (!std::isfinite(lambda) || lambda <= 0) lambda = closed_form(pairs_, std::vector<bool>(n, true), rw, q);
  if (!std::isfinite(lambda) || lambda <= 0) {
    valid_ = false;
    return;
  }
  for (int round = 0; round < q.rounds; ++round) {
    std::vector<std::pair<double, double>> res(n);
    for (std::size_t i = 0; i < n; ++i) res[i] = {weighted_residual(pairs_[i], lambda, q), rw[i]};
    // Robust spread of the residuals (1.4826 MAD about zero: residuals are >= 0), recency-weighted.
    const double sigma = 1.4826 * weighted_median(res);
    const double limit = std::max(q.outlier_k * sigma, q.residual_floor_m);
    std::vector<bool> next(n);
    for (std::size_t i = 0; i < n; ++i) next[i] = res[i].first <= limit;
    if (std::count(next.begin(), next.end(), true) < q.min_pairs) break;
    const double l = closed_form(pairs_, next, rw, q);
    if (!std::isfinite(l) || l <= 0) break;
    const bool same = next == use;
    use = next;
    lambda = l;
    if (same) break;
  }
  // Relative std: residual spread of the inliers over the information sum |p|^2 (axis- and
  // recency-weighted; the spread with the effective number of pairs (sum r)^2 / sum r^2).
  double info = 0, r2 = 0, sw = 0, sw2 = 0;
  int k = 0, k_landpad = 0, k_floor = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!use[i]) continue;
    k_landpad += pairs_[i].from_landpad ? 1 : 0;
    k_floor += pairs_[i].from_floor ? 1 : 0;
    const Eigen::Vector3d w = weights(pairs_[i], q);
    info += rw[i] * pairs_[i].visual.cwiseProduct(pairs_[i].visual).dot(w);
    const double r = weighted_residual(pairs_[i], lambda, q);
    r2 += rw[i] * r * r;
    sw += rw[i];
    sw2 += rw[i] * rw[i];
    ++k;
  }
  const double n_eff = sw2 > 0 ? sw * sw / sw2 : 0.0;
  const double var_r = n_eff > 1.0 ? r2 / sw * n_eff / (n_eff - 1.0) : r2 / std::max(sw, 1e-12);
  const double sigma_r = std::max(std::sqrt(var_r), q.sigma_metric);
  scale_ = lambda;
  rel_std_ = info > 0 ? sigma_r / std::sqrt(info) / lambda : 1.0;
  inliers_ = k;
  landpad_inliers_ = k_landpad;
  floor_inliers_ = k_floor;
  valid_ = true;
}

}  // namespace alight::slam
