#pragma once
// The bare ellipse detector against OpenCV's EdgeDrawing on photographs with hand-labelled
// ellipses (issue 2: "on real photographs of circles and rings it should find at least as many
// ellipses as EdgeDrawing, with as few false ones, in less time per image").
//
// Protocol. The truth is a YAML file of ellipses per image, in image pixels (x right, y down,
// origin at the centre of the top-left pixel; a >= b semi-axes; theta_deg the angle of a from x
// toward y, OpenCV's convention). A detection is true when it overlaps a truth ellipse by at least
// min_iou (area of intersection over union; 0.8 is the usual bar in the ellipse-detection
// literature), one detection per truth ellipse, best overlaps first; every other detection is
// false. Both detectors run on the same grey image with their default parameters.

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "alight/core/result.h"
#include "alight/ellipse/ellipse.h"

namespace alight::eval {

/// One photograph's labelled ellipses.
struct PhotoTruth {
  std::string file;  ///< relative to PhotoSet::source_dir (or absolute)
  std::string note;  ///< what is in the picture, what was left unlabelled and why
  std::vector<Ellipse> ellipses;
  /// Ambiguous structures (a specular highlight, an outline cut by the border or by another
  /// object): a detection on one counts neither as found nor as false.
  std::vector<Ellipse> ignore;
};

struct PhotoSet {
  std::string source_dir;  ///< where the images are
  double min_iou = 0.8;
  std::vector<PhotoTruth> images;
};

/// Reads a truth file (format in data/photos/opencv_samples.yaml); one-line error when it is
/// missing or malformed (unknown keys, an ellipse that is not [cx, cy, a, b, theta_deg] with
/// a >= b > 0).
Result<PhotoSet> load_photo_truth(const std::string& path);

/// EdgeDrawing's ellipse (cv::ximgproc::EdgeDrawing::detectEllipses: cx, cy, r, a', b',
/// angle_deg, with semi-axes r + a' and r + b', r > 0 for circles) as an Ellipse (a >= b).
Ellipse from_edge_drawing(const cv::Vec6d& v);

/// EdgeDrawing (default parameters: detectEdges then detectEllipses) on a grey image.
std::vector<Ellipse> edge_drawing_ellipses(const cv::Mat& gray);

/// Area of intersection over area of union of two ellipses, counted on a grid fine enough for
/// 1 % accuracy (20 samples across the smaller minor axis, at most 400 along the union's bounding
/// box, so coarser for needle-thin ellipses); 0 for disjoint boxes.
double ellipse_iou(const Ellipse& x, const Ellipse& y);

struct MatchCount {
  int truth = 0, found = 0;
  int true_pos = 0;   ///< truth ellipses matched by a detection
  int false_pos = 0;  ///< detections matching no truth ellipse (nor an ignored one)
  int ignored = 0;    ///< detections on an ignored structure
};

/// One-to-one matching of found to truth by IoU >= min_iou, the best overlaps first; a detection
/// left over that overlaps an `ignore` ellipse by min_iou is ignored. found_to_truth (optional)
/// receives, per detection, its truth index, -1 (false) or -2 (ignored).
MatchCount match_ellipses(const std::vector<Ellipse>& truth, const std::vector<Ellipse>& found,
                          double min_iou, std::vector<int>* found_to_truth = nullptr,
                          const std::vector<Ellipse>& ignore = {});

/// A synthetic stand-in for photographs of piled round objects, with exact truth: 4-9 filled
/// ellipses (b 10-70 px, a/b 1-2, each darker or brighter than a cloudy grey background, so
/// that an outline's edge polarity can change along it) drawn one over another, then blur
/// (0.5-1.5 px), noise (1-5 grey levels) and JPEG (quality 60-95). Deterministic in seed.
struct OcclusionScene {
  cv::Mat image;                  ///< CV_8UC1, 640 x 360
  std::vector<Ellipse> ellipses;  ///< in drawing order (later ones cover earlier ones)
  /// Per ellipse: the fraction of its outline left visible (not under a later ellipse, 2 px
  /// of margin, and inside the image), from 180 samples of the parametric angle.
  std::vector<double> visible;
};
OcclusionScene occlusion_scene(unsigned seed);

}  // namespace alight::eval
