#include "steps.h"

#include <array>
#include <cmath>

namespace alight::landpad_steps {

namespace {

inline int otsu_bin(float v) { return static_cast<int>(std::fmin(255.0f, std::fmax(0.0f, v)) + 0.5f); }

// Otsu's threshold from the 256-bin histogram of n values.
OtsuResult otsu_from_histogram(const std::array<double, 256>& hist, double n) {
  OtsuResult r;
  double sum_all = 0.0;
  for (int i = 0; i < 256; ++i) sum_all += i * hist[i];
  // Maximise the between-class variance; where it is flat (empty bins between well separated
  // modes) take the middle of the plateau rather than its first bin.
  double w0 = 0.0, sum0 = 0.0, best = -1.0;
  int t_lo = -1, t_hi = -1;
  for (int t = 0; t < 255; ++t) {
    w0 += hist[t];
    sum0 += t * hist[t];
    const double w1 = n - w0;
    if (w0 <= 0.0 || w1 <= 0.0) continue;
    const double m0 = sum0 / w0, m1 = (sum_all - sum0) / w1;
    const double between = w0 * w1 * (m0 - m1) * (m0 - m1);  // n^2 x between-class variance
    if (between > best * (1.0 + 1e-12)) {
      best = between;
      t_lo = t_hi = t;
      r.valid = true;
      r.mean_dark = m0;
      r.mean_bright = m1;
    } else if (t == t_hi + 1 && between >= best * (1.0 - 1e-12)) {
      t_hi = t;
    }
  }
  r.threshold = 0.5 * (t_lo + t_hi);
  return r;
}

}  // namespace

OtsuResult otsu_threshold(const std::vector<float>& values) {
  if (values.empty()) return {};
  std::array<double, 256> hist{};
  for (const float v : values) hist[otsu_bin(v)] += 1.0;
  return otsu_from_histogram(hist, static_cast<double>(values.size()));
}

OtsuResult otsu_threshold(const float* base, std::span<const int> idx) {
  if (idx.empty()) return {};
  // Counts in four interleaved integer histograms (neighbouring pixels often share a bin: one
  // histogram would chain each increment on the previous one's store). Exact integer counts,
  // so the same histogram as the double one above.
  std::array<std::array<int, 256>, 4> part{};
  size_t k = 0;
  for (; k + 4 <= idx.size(); k += 4)
    for (size_t q = 0; q < 4; ++q) ++part[q][otsu_bin(base[idx[k + q]])];
  for (; k < idx.size(); ++k) ++part[0][otsu_bin(base[idx[k]])];
  std::array<double, 256> hist;
  for (int b = 0; b < 256; ++b)
    hist[b] = static_cast<double>(part[0][b] + part[1][b] + part[2][b] + part[3][b]);
  return otsu_from_histogram(hist, static_cast<double>(idx.size()));
}

double normalized_cross_correlation(const float* a, const float* b, std::size_t n) {
  if (n == 0) return 0.0;
  double ma = 0.0, mb = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    ma += a[i];
    mb += b[i];
  }
  ma /= double(n);
  mb /= double(n);
  double sab = 0.0, saa = 0.0, sbb = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double da = a[i] - ma, db = b[i] - mb;
    sab += da * db;
    saa += da * da;
    sbb += db * db;
  }
  if (saa <= 1e-12 * double(n) || sbb <= 1e-12 * double(n)) return 0.0;
  return sab / std::sqrt(saa * sbb);
}

namespace {
double wrap180(double a) {
  if (a >= 0.0 && a < 180.0) return a;  // the common case, without fmod
  if (a >= -180.0 && a < 0.0) return a + 180.0;
  if (a >= 180.0 && a < 360.0) return a - 180.0;
  a = std::fmod(a, 180.0);
  return a < 0.0 ? a + 180.0 : a;
}
}  // namespace

std::optional<double> dominant_line_angle_deg(const std::vector<LineVote>& votes, int bins,
                                              int refine_iterations) {
  if (votes.empty() || bins <= 0 || bins > 180) return std::nullopt;
  const double width = 180.0 / bins;
  std::array<double, 180> weight{}, sum{};  // bins <= 180 (checked above)
  for (const auto& v : votes) {
    if (!(v.weight > 0.0)) continue;
    const double a = wrap180(v.angle_deg);
    const int b = std::min(bins - 1, static_cast<int>(a / width));
    weight[b] += v.weight;
    sum[b] += v.weight * a;
  }
  int best = -1;
  for (int b = 0; b < bins; ++b)
    if (weight[b] > 0.0 && (best < 0 || weight[b] > weight[best])) best = b;
  if (best < 0) return std::nullopt;
  double alpha = sum[best] / weight[best];  // the paper: mean of the angles in the winning bin
  for (int it = 0; it < refine_iterations; ++it) {
    double w = 0.0, s = 0.0;
    for (const auto& v : votes) {
      if (!(v.weight > 0.0)) continue;
      // offset from alpha in (-90, 90]
      double d = wrap180(v.angle_deg - alpha + 90.0) - 90.0;
      if (std::abs(d) > 0.5 * width) continue;
      w += v.weight;
      s += v.weight * d;
    }
    if (w <= 0.0) break;
    alpha = wrap180(alpha + s / w);
  }
  return alpha;
}

}  // namespace alight::landpad_steps
