#include "alight/slam/scale_estimator.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "alight/core/stats.h"

namespace alight::slam {

std::string ScaleParams::validate() const {
  if (!(sigma_visual > 0) || !(sigma_metric > 0)) return "scale: sigmas must be positive";
  if (!(horizontal_weight >= 0 && horizontal_weight <= 1)) return "scale: horizontal_weight must be in [0, 1]";
  if (!(window_s > 0)) return "scale: window_s must be positive";
  if (!(outlier_k > 0)) return "scale: outlier_k must be positive";
  if (min_pairs < 1 || max_pairs < min_pairs) return "scale: need 1 <= min_pairs <= max_pairs";
  if (rounds < 1) return "scale: rounds must be >= 1";
  return {};
}

namespace {

Eigen::Vector3d weights(const ScalePair& p, const ScaleParams& params) {
  return {params.horizontal_weight, params.horizontal_weight, p.vertical_valid ? 1.0 : 0.0};
}

double weighted_residual(const ScalePair& p, double lambda, const ScaleParams& params) {
  const Eigen::Vector3d r = p.metric - lambda * p.visual;
  return std::sqrt(r.cwiseProduct(r).dot(weights(p, params)));
}

}  // namespace

ScaleEstimator::ScaleEstimator(ScaleParams params) : params_(params) {}

void ScaleEstimator::clear() {
  pairs_.clear();
  valid_ = false;
  scale_ = 1.0;
  rel_std_ = 1.0;
  inliers_ = 0;
}

double ScaleEstimator::closed_form(const std::vector<ScalePair>& pairs, const std::vector<bool>& use,
                                   const ScaleParams& params) {
  // The ML closed form (shared/ardrone2.md), each sum weighted per axis.
  double mm = 0, pp = 0, pm = 0;
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    if (!use[i]) continue;
    const Eigen::Vector3d w = weights(pairs[i], params);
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
  estimate();
  return true;
}

void ScaleEstimator::estimate() {
  const std::size_t n = pairs_.size();
  if (static_cast<int>(n) < params_.min_pairs) {
    valid_ = false;
    return;
  }
  // Robust start: the median of the per-pair least-squares ratios (p.m / p.p, weighted).
  std::vector<double> ratios;
  for (const auto& pr : pairs_) {
    const Eigen::Vector3d w = weights(pr, params_);
    const double pp = pr.visual.cwiseProduct(pr.visual).dot(w);
    if (pp > 1e-12) ratios.push_back(pr.visual.cwiseProduct(pr.metric).dot(w) / pp);
  }
  std::vector<bool> use(n, false);
  double lambda = median(ratios);
  if (!std::isfinite(lambda) || lambda <= 0) lambda = closed_form(pairs_, std::vector<bool>(n, true), params_);
  if (!std::isfinite(lambda) || lambda <= 0) {
    valid_ = false;
    return;
  }
  for (int round = 0; round < params_.rounds; ++round) {
    std::vector<double> res(n);
    for (std::size_t i = 0; i < n; ++i) res[i] = weighted_residual(pairs_[i], lambda, params_);
    // Robust spread of the residuals of all pairs (1.4826 MAD about zero: residuals are >= 0).
    const double sigma = 1.4826 * median(res);
    const double limit = std::max(params_.outlier_k * sigma, params_.residual_floor_m);
    std::vector<bool> next(n);
    for (std::size_t i = 0; i < n; ++i) next[i] = res[i] <= limit;
    if (std::count(next.begin(), next.end(), true) < params_.min_pairs) break;
    const double l = closed_form(pairs_, next, params_);
    if (!std::isfinite(l) || l <= 0) break;
    const bool same = next == use;
    use = next;
    lambda = l;
    if (same) break;
  }
  // Relative std: residual spread of the inliers over the information sum |p|^2 (weighted).
  double info = 0, r2 = 0;
  int k = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!use[i]) continue;
    const Eigen::Vector3d w = weights(pairs_[i], params_);
    info += pairs_[i].visual.cwiseProduct(pairs_[i].visual).dot(w);
    const double r = weighted_residual(pairs_[i], lambda, params_);
    r2 += r * r;
    ++k;
  }
  const double sigma_r = std::max(std::sqrt(r2 / std::max(1, k - 1)), params_.sigma_metric);
  scale_ = lambda;
  rel_std_ = info > 0 ? sigma_r / std::sqrt(info) / lambda : 1.0;
  inliers_ = k;
  valid_ = true;
}

}  // namespace alight::slam
