#pragma once
// Steps 2-3 of the ellipse detector: edge linking into ordered contours and Douglas-Peucker
// line segmentation. Plain functions over plain buffers, reusable by other stages.

#include <opencv2/core/mat.hpp>
#include <span>
#include <vector>

namespace alight {

/// One ordered chain of 8-connected edge pixels: points[begin, end) of the owning buffer.
struct Contour {
  int begin = 0;
  int end = 0;
  bool closed = false;  ///< the last point is 8-adjacent to the first (a loop)
  int size() const { return end - begin; }
};

/// Links the non-zero pixels of `edges` (CV_8UC1, thin edges such as Canny's) into ordered
/// contours by 8-connected tracing. Each pixel is used once; at junctions the trace keeps the
/// straightest continuation and the other branches become their own contours; a seed in the
/// middle of a curve is traced both ways, so a thin curve never doubles back. Contours with
/// fewer than min_length pixels are dropped. `points` receives the pixel positions (x, y).
/// `scratch` is a reusable buffer (any content; resized as needed).
void link_edges(const cv::Mat& edges, int min_length, std::vector<cv::Point>& points,
                std::vector<Contour>& contours, cv::Mat& scratch);

/// As above, for an edge map already stored with a one-pixel zero border inside `padded`
/// (CV_8UC1, (h+2) x (w+2), edges = 255); traced pixels are marked 128 (still non-zero).
/// With the image gradients dx, dy (CV_16SC1, h x w, continuous), a contour only continues into
/// a neighbour whose gradient points to the same side (positive dot product): the two edges of
/// a thin dark or bright line, a pixel or two apart, stay two contours.
void link_edges_padded(cv::Mat& padded, int min_length, std::vector<cv::Point>& points,
                       std::vector<Contour>& contours, const cv::Mat* dx = nullptr,
                       const cv::Mat* dy = nullptr);

/// Douglas-Peucker simplification of the open polyline pts (Douglas & Peucker 1973): appends to
/// `vertices` the indices (into pts) of the kept points, first and last included, in order; every
/// point lies within eps of the simplified polyline.
void douglas_peucker(std::span<const cv::Point2f> pts, double eps, std::vector<int>& vertices);

/// Douglas-Peucker for a closed loop: splits at the point farthest from pts[0], simplifies both
/// halves; the last index is not repeated (the polygon closes from the last vertex to vertex 0).
void douglas_peucker_closed(std::span<const cv::Point2f> pts, double eps,
                            std::vector<int>& vertices);

}  // namespace alight
