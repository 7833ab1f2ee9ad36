#include "alight/ellipse/contours.h"

#include <algorithm>
#include <bit>
#include <cassert>
#include <cmath>
#include <cstring>

namespace alight {

namespace {

// The seed scan reads 8 pixels as one little-endian word.
static_assert(std::endian::native == std::endian::little);
constexpr uint8_t kEdge = 255;    // untraced edge pixel
constexpr uint8_t kTraced = 128;  // traced edge pixel

// Directions: E, SE, S, SW, W, NW, N, NE (image y down).
constexpr int kDx[8] = {1, 1, 0, -1, -1, -1, 0, 1};
constexpr int kDy[8] = {0, 1, 1, 1, 0, -1, -1, -1};

struct Tracer {
  uint8_t* base;
  int stride;
  int off[8];
  // Gradients (image coordinates = padded - 1), or null: then any edge neighbour continues.
  const int16_t* gx = nullptr;
  const int16_t* gy = nullptr;
  int gstride = 0;
  int goff[8] = {};  // index offsets into gx, gy of the eight directions

  explicit Tracer(cv::Mat& padded) : base(padded.data), stride(int(padded.step)) {
    for (int d = 0; d < 8; ++d) off[d] = kDy[d] * stride + kDx[d];
  }

  // One edge continues into a neighbour only if their gradients point to the same side: the
  // two edges of a thin line (or of a ring's inner and outer boundary a pixel apart) have
  // opposite gradients and stay separate contours. `gi`: the pixel's index into gx, gy.
  template <bool kGradients>
  bool same_side(int gi, int gxi, int gyi, int d) const {
    if constexpr (!kGradients) {
      return true;
    } else {
      const int j = gi + goff[d];
      return gxi * gx[j] + gyi * gy[j] > 0;
    }
  }

  // Follows untraced pixels from (x, y) (padded coordinates), preferring the smallest turn
  // relative to `dir` (or 4-neighbours first when dir < 0). Appends the visited pixels (image
  // coordinates) and returns the first direction taken, or -1 if none.
  int trace(int x, int y, int dir, std::vector<cv::Point>& out) {
    return gx ? trace_impl<true>(x, y, dir, out) : trace_impl<false>(x, y, dir, out);
  }

  template <bool kGradients>
  int trace_impl(int x, int y, int dir, std::vector<cv::Point>& out) {
    uint8_t* p = base + y * stride + x;
    // The gradient index and values move with p (one load per pixel, not per neighbour tried).
    int gi = kGradients ? (y - 1) * gstride + (x - 1) : 0;
    int first = -1;
    for (;;) {
      const int gxi = kGradients ? gx[gi] : 0, gyi = kGradients ? gy[gi] : 0;
      int next = -1;
      if (dir < 0) {
        static constexpr int kOrder[8] = {0, 2, 4, 6, 1, 3, 5, 7};
        for (int d : kOrder) {
          if (p[off[d]] == kEdge && same_side<kGradients>(gi, gxi, gyi, d)) {
            next = d;
            break;
          }
        }
      } else {
        static constexpr int kTurn[7] = {0, 1, -1, 2, -2, 3, -3};
        for (int t : kTurn) {
          const int d = (dir + t) & 7;
          if (p[off[d]] == kEdge && same_side<kGradients>(gi, gxi, gyi, d)) {
            next = d;
            break;
          }
        }
      }
      if (next < 0) return first;
      if (first < 0) first = next;
      p += off[next];
      if constexpr (kGradients) gi += goff[next];
      x += kDx[next];
      y += kDy[next];
      *p = kTraced;
      out.emplace_back(x - 1, y - 1);
      dir = next;
    }
  }
};

}  // namespace

void link_edges_padded(cv::Mat& padded, int min_length, std::vector<cv::Point>& points,
                       std::vector<Contour>& contours, const cv::Mat* dx, const cv::Mat* dy) {
  assert(padded.type() == CV_8UC1);
  points.clear();
  contours.clear();
  const int H = padded.rows - 2, W = padded.cols - 2;
  if (H <= 0 || W <= 0) return;
  Tracer tr(padded);
  if (dx && dy) {
    CV_Assert(dx->type() == CV_16SC1 && dy->type() == CV_16SC1 && dx->size() == dy->size() &&
              dx->rows == H && dx->cols == W && dx->isContinuous() && dy->isContinuous());
    tr.gx = dx->ptr<int16_t>();
    tr.gy = dy->ptr<int16_t>();
    tr.gstride = W;
    for (int d = 0; d < 8; ++d) tr.goff[d] = kDy[d] * W + kDx[d];
  }
  std::vector<cv::Point> bwd;
  // Traces the contour through the untraced edge pixel (x, y) (padded coordinates).
  auto seed = [&](int x, int y, uint8_t* px) {
    *px = kTraced;
    const int begin = int(points.size());
    bwd.clear();
    // Seed is traced both ways: forward into `points` after the seed, backward into `bwd`.
    points.emplace_back(x - 1, y - 1);
    const int d1 = tr.trace(x, y, -1, points);
    if (d1 >= 0) tr.trace(x, y, (d1 + 4) & 7, bwd);
    const int fwd_end = int(points.size());
    bool closed = false;
    if (bwd.empty()) {
      const cv::Point q = points.back() - points[begin];
      closed = fwd_end - begin >= 8 && std::abs(q.x) <= 1 && std::abs(q.y) <= 1;
    } else {
      // points = reverse(bwd) + seed + fwd.
      points.insert(points.begin() + begin, bwd.rbegin(), bwd.rend());
    }
    const int end = int(points.size());
    if (end - begin < min_length) {
      points.resize(begin);
      return;
    }
    contours.push_back({begin, end, closed});
  };
  // Raster scan for seeds, 8 bytes at a time: the pixels are 0, kTraced (128) or kEdge (255),
  // so the untraced edge pixels are the bytes with bit 0 set. A trace marks pixels further on in
  // the same word, which is therefore reloaded after each seed.
  constexpr uint64_t kBit0 = 0x0101010101010101ull;
  for (int y = 1; y <= H; ++y) {
    uint8_t* row = padded.ptr<uint8_t>(y);
    int x0 = 1;
    for (; x0 + 8 <= W + 1; x0 += 8) {
      uint64_t word;
      std::memcpy(&word, row + x0, 8);
      uint64_t m = word & kBit0;
      while (m != 0) {
        const int b = __builtin_ctzll(m) >> 3;
        if (row[x0 + b] == kEdge) seed(x0 + b, y, row + x0 + b);  // (not another odd value)
        if (b == 7) break;
        std::memcpy(&word, row + x0, 8);
        m = word & kBit0 & (~uint64_t{0} << (8 * (b + 1)));
      }
    }
    for (int x = x0; x <= W; ++x)
      if (row[x] == kEdge) seed(x, y, row + x);
  }
}

void link_edges(const cv::Mat& edges, int min_length, std::vector<cv::Point>& points,
                std::vector<Contour>& contours, cv::Mat& scratch) {
  assert(edges.type() == CV_8UC1);
  scratch.create(edges.rows + 2, edges.cols + 2, CV_8UC1);
  scratch.setTo(0);
  cv::Mat inner = scratch(cv::Rect(1, 1, edges.cols, edges.rows));
  inner.setTo(kEdge, edges);
  link_edges_padded(scratch, min_length, points, contours);
}

namespace {

// Squared distance from p to the line through a, b (to a if a == b), times 1.
inline double dist2_to_line(const cv::Point2f& p, const cv::Point2f& a, const cv::Point2f& b) {
  const double ux = b.x - a.x, uy = b.y - a.y;
  const double vx = p.x - a.x, vy = p.y - a.y;
  const double l2 = ux * ux + uy * uy;
  if (l2 < 1e-12) return vx * vx + vy * vy;
  const double c = ux * vy - uy * vx;
  return c * c / l2;
}

// Appends the kept interior indices of pts[i0..i1] (exclusive of both ends) in order.
void dp_range(std::span<const cv::Point2f> pts, int i0, int i1, double eps2, std::vector<int>& out,
              std::vector<std::pair<int, int>>& stack) {
  // Iterative, depth-first, right part pushed first so indices come out ordered.
  stack.clear();
  stack.emplace_back(i0, i1);
  while (!stack.empty()) {
    auto [a, b] = stack.back();
    stack.pop_back();
    if (b - a < 2) {
      if (b != i1) out.push_back(b);
      continue;
    }
    double best = -1;
    int k = -1;
    for (int i = a + 1; i < b; ++i) {
      const double d2 = dist2_to_line(pts[i], pts[a], pts[b]);
      if (d2 > best) {
        best = d2;
        k = i;
      }
    }
    if (best > eps2) {
      stack.emplace_back(k, b);
      stack.emplace_back(a, k);
    } else if (b != i1) {
      out.push_back(b);
    }
  }
}

}  // namespace

void douglas_peucker(std::span<const cv::Point2f> pts, double eps, std::vector<int>& vertices) {
  const int n = int(pts.size());
  if (n == 0) return;
  vertices.push_back(0);
  if (n == 1) return;
  thread_local std::vector<std::pair<int, int>> stack;
  dp_range(pts, 0, n - 1, eps * eps, vertices, stack);
  vertices.push_back(n - 1);
}

void douglas_peucker_closed(std::span<const cv::Point2f> pts, double eps,
                            std::vector<int>& vertices) {
  const int n = int(pts.size());
  if (n < 3) {
    douglas_peucker(pts, eps, vertices);
    return;
  }
  int k = 0;
  double best = -1;
  for (int i = 1; i < n; ++i) {
    const double dx = pts[i].x - pts[0].x, dy = pts[i].y - pts[0].y;
    const double d2 = dx * dx + dy * dy;
    if (d2 > best) {
      best = d2;
      k = i;
    }
  }
  thread_local std::vector<std::pair<int, int>> stack;
  const double eps2 = eps * eps;
  vertices.push_back(0);
  dp_range(pts, 0, k, eps2, vertices, stack);
  vertices.push_back(k);
  dp_range(pts, k, n - 1, eps2, vertices, stack);
  // The closing side: from the last point back to pts[0] is one pixel; keep n-1 only if it is
  // needed to stay within eps of the chord k..0.
  if (k != n - 1) {
    bool need = false;
    const int last = vertices.back();
    for (int i = last + 1; i < n && !need; ++i)
      need = dist2_to_line(pts[i], pts[last], pts[0]) > eps2;
    if (need) vertices.push_back(n - 1);
  }
}

}  // namespace alight
