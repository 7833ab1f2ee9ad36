#pragma once
// Step 1 of the ellipse detector: Canny edge detection (Canny 1986) on precomputed 3x3 Sobel
// gradients, written for speed: L1 magnitude, non-maximum suppression in four quantised
// directions, hysteresis from strong to 8-connected weak pixels.

#include <opencv2/core/mat.hpp>
#include <vector>

namespace alight {

/// Edge map of the gradients dx, dy (CV_16SC1, same size): 255 on edges, 0 elsewhere, written
/// into `padded` ((h+2) x (w+2) CV_8UC1, reallocated if needed) with a one-pixel zero border, the
/// layout link_edges_padded() reads. Thresholds are on |dx| + |dy|: pixels above `high` start
/// edges, which continue through pixels above `low`. Returns the number of edge pixels.
/// `stack` is scratch for the hysteresis, grown to h * w entries and kept for the next call.
int canny_padded(const cv::Mat& dx, const cv::Mat& dy, int low, int high, cv::Mat& padded,
                 std::vector<uint8_t*>& stack);

/// Median of |dx| + |dy| over every other pixel of every other row (for adaptive thresholds).
int median_gradient(const cv::Mat& dx, const cv::Mat& dy, std::vector<int>& hist);

}  // namespace alight
