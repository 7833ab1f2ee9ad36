#include "alight/ellipse/edges.h"

#include <algorithm>
#include <bit>
#include <cassert>
#include <cstdlib>
#include <cstring>

namespace alight {

namespace {
// The strong-pixel scan reads 8 bytes as one little-endian word.
static_assert(std::endian::native == std::endian::little);
constexpr uint8_t kWeak = 1, kStrong = 2, kEdge = 255;
}

// Integer arithmetic only, so the AVX2 clone (picked at load time on CPUs that have it; the
// default one elsewhere) gives bit-identical edges with twice the vector width.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
__attribute__((target_clones("avx2", "default")))
#endif
int canny_padded(const cv::Mat& dx, const cv::Mat& dy, int low, int high, cv::Mat& padded,
                 std::vector<uint8_t*>& stack) {
  assert(dx.type() == CV_16SC1 && dy.type() == CV_16SC1 && dx.size() == dy.size());
  const int H = dx.rows, W = dx.cols;
  padded.create(H + 2, W + 2, CV_8UC1);
  if (H < 3 || W < 3) {
    padded.setTo(0);
    return 0;
  }
  // Only the one-pixel border needs clearing: every interior pixel is written below.
  std::memset(padded.ptr<uint8_t>(0), 0, W + 2);
  std::memset(padded.ptr<uint8_t>(H + 1), 0, W + 2);
  for (int y = 1; y <= H; ++y) {
    uint8_t* r = padded.ptr<uint8_t>(y);
    r[0] = r[W + 1] = 0;
  }
  // Magnitude rows with one column of padding on each side, three rows kept (y-1, y, y+1).
  std::vector<int> buf(3 * (W + 2), 0);
  int* rows[3] = {buf.data() + 1, buf.data() + (W + 2) + 1, buf.data() + 2 * (W + 2) + 1};
  auto magnitude = [&](int y, int* m) {
    if (y < 0 || y >= H) {
      std::fill(m - 1, m + W + 1, 0);
      return;
    }
    const int16_t* gx = dx.ptr<int16_t>(y);
    const int16_t* gy = dy.ptr<int16_t>(y);
    for (int x = 0; x < W; ++x) m[x] = std::abs(int(gx[x])) + std::abs(int(gy[x]));
    m[-1] = m[W] = 0;
  };
  magnitude(-1, rows[0]);
  magnitude(0, rows[1]);
  const int step = int(padded.step);
  // The hysteresis stack as a plain array with a local top pointer (a vector's end pointer would
  // be reloaded after every byte store, which may alias it). Every pixel is pushed at most once
  // (strong ones by the scan, weak ones when they become edges), so H * W entries suffice, plus
  // one: the branch-free pushes below store an entry at the top before deciding to keep it. The
  // buffer is kept across calls.
  const size_t capacity = size_t(H) * size_t(W) + 1;
  if (stack.size() < capacity) stack.resize(capacity);
  uint8_t** const bottom = stack.data();
  uint8_t** top = bottom;
  constexpr int kShift = 15;
  constexpr int kTg22 = int(0.4142135623730950488016887242097 * (1 << kShift) + 0.5);
  for (int y = 0; y < H; ++y) {
    magnitude(y + 1, rows[2]);
    const int* mp = rows[0];
    const int* m = rows[1];
    const int* mn = rows[2];
    const int16_t* gx = dx.ptr<int16_t>(y);
    const int16_t* gy = dy.ptr<int16_t>(y);
    uint8_t* out = padded.ptr<uint8_t>(y + 1) + 1;
    // Branch-free (vectorisable): the two neighbours along the quantised gradient direction are
    // selected with masks.
    for (int x = 0; x < W; ++x) {
      const int v = m[x];
      const int gxv = gx[x], gyv = gy[x];
      const int ax = gxv < 0 ? -gxv : gxv, ay = gyv < 0 ? -gyv : gyv;
      const int tg22x = ax * kTg22;
      const int yy = ay << kShift;
      const int mh = -int(yy < tg22x);
      const int mv = -int(yy > tg22x + (ax << (kShift + 1))) & ~mh;
      const int md = ~(mh | mv);
      const int ms = -int((gxv ^ gyv) >= 0) & md;  // diagonal, gradient along (1, 1)
      const int mo = md & ~ms;                     // diagonal, gradient along (1, -1)
      const int na = (m[x - 1] & mh) | (mp[x] & mv) | (mp[x - 1] & ms) | (mp[x + 1] & mo);
      const int nb = (m[x + 1] & mh) | (mn[x] & mv) | (mn[x + 1] & ms) | (mn[x - 1] & mo);
      const int keep = int(v > low) & int(v > na) & int(v >= nb);
      out[x] = uint8_t(keep + (keep & int(v > high)));  // 0, kWeak or kStrong
    }
    // Strong pixels seed the hysteresis: 8 bytes at a time, the strong ones (value 2, the only
    // value with bit 1 set). A word with any is pushed byte by byte without branches: each
    // byte's address is stored and the top advances by its strong bit (a loop over the set bits
    // mispredicts its exit on almost every such word).
    int x = 0;
    for (; x + 8 <= W; x += 8) {
      uint64_t word;
      std::memcpy(&word, out + x, 8);
      const uint64_t strong = (word & 0x0202020202020202ull) >> 1;
      if (strong == 0) continue;
      for (int b = 0; b < 8; ++b) {
        *top = out + x + b;
        top += (strong >> (8 * b)) & 1;
      }
    }
    for (; x < W; ++x)
      if (out[x] == kStrong) *top++ = out + x;
    std::rotate(rows, rows + 1, rows + 3);
  }
  // Hysteresis: strong pixels and the weak pixels 8-connected to them become edges.
  const int off[8] = {-step - 1, -step, -step + 1, -1, 1, step - 1, step, step + 1};
  int count = 0;
  for (uint8_t** s = bottom; s != top; ++s) **s = kEdge;
  while (top != bottom) {
    uint8_t* p = *--top;
    ++count;
    for (int o : off) {
      uint8_t* q = p + o;
      if (*q == kWeak) {
        *q = kEdge;
        *top++ = q;
      }
    }
  }
  // Drop the weak pixels not reached (the border is zero, so neighbours never leave the buffer).
  for (int y = 1; y <= H; ++y) {
    uint8_t* r = padded.ptr<uint8_t>(y);
    for (int x = 1; x <= W; ++x) r[x] = r[x] == kEdge ? kEdge : 0;
  }
  return count;
}

int median_gradient(const cv::Mat& dx, const cv::Mat& dy, std::vector<int>& hist) {
  constexpr int kBins = 2048;
  // Four interleaved histograms, one per sample of every four along the row: neighbouring
  // pixels mostly fall into the same bin, and one histogram would chain every increment to the
  // previous one through memory. Their sum is the histogram of all samples.
  constexpr int kWays = 4;
  hist.assign(kWays * kBins, 0);
  int* const h = hist.data();
  int count = 0;
  for (int y = 0; y < dx.rows; y += 2) {
    const int16_t* gx = dx.ptr<int16_t>(y);
    const int16_t* gy = dy.ptr<int16_t>(y);
    auto bin = [&](int x) {
      return std::min(std::abs(int(gx[x])) + std::abs(int(gy[x])), kBins - 1);
    };
    int x = 0;
    for (; x + 6 < dx.cols; x += 8) {
      ++h[bin(x)];
      ++h[kBins + bin(x + 2)];
      ++h[2 * kBins + bin(x + 4)];
      ++h[3 * kBins + bin(x + 6)];
    }
    for (; x < dx.cols; x += 2) ++h[bin(x)];
    count += (dx.cols + 1) / 2;
  }
  int acc = 0, median = 0;
  for (; median < kBins; ++median) {
    acc += h[median] + h[kBins + median] + h[2 * kBins + median] + h[3 * kBins + median];
    if (2 * acc >= count) break;
  }
  return median;
}

}  // namespace alight
