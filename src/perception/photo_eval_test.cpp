// The photograph evaluation's parts on known geometry: EdgeDrawing's output convention, the
// overlap measure against the closed form for two circles, the one-to-one matching, and the truth
// file's errors.
#include "alight/perception/photo_eval.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <opencv2/imgproc.hpp>

#include "alight/ellipse/detector.h"

namespace alight::eval {
namespace {

Ellipse make(double cx, double cy, double a, double b, double theta_deg) {
  Ellipse e;
  e.cx = cx;
  e.cy = cy;
  e.a = a;
  e.b = b;
  e.theta = theta_deg * std::numbers::pi / 180.0;
  return e;
}

// GIVEN a grey image with a dark, tilted ellipse outline and a circle drawn at known parameters
// WHEN EdgeDrawing runs THEN its output, converted, overlaps each drawn shape by >= 0.9 (a wrong
// reading of its Vec6d, e.g. axes without the radius term or the angle in radians, does not).
TEST(PhotoEval, EdgeDrawingsOutputIsReadAsSemiAxesAndDegrees) {
  cv::Mat img(240, 320, CV_8UC1, cv::Scalar(200));
  const Ellipse tilted = make(110, 120, 60, 30, 25);
  const Ellipse circle = make(250, 110, 35, 35, 0);
  cv::ellipse(img, cv::Point2d(tilted.cx, tilted.cy), cv::Size2d(tilted.a, tilted.b), 25, 0, 360,
              cv::Scalar(40), 2, cv::LINE_AA);
  cv::circle(img, cv::Point(250, 110), 35, cv::Scalar(40), 2, cv::LINE_AA);
  const std::vector<Ellipse> found = edge_drawing_ellipses(img);
  for (const Ellipse& truth : {tilted, circle}) {
    double best = 0;
    for (const Ellipse& e : found) best = std::max(best, ellipse_iou(truth, e));
    EXPECT_GT(best, 0.9) << "shape at " << truth.cx << ", " << truth.cy;
  }
  // The same converter on hand-made vectors: a circle (r > 0) and an ellipse given b > a.
  const Ellipse c = from_edge_drawing({10, 20, 5, 0, 0, 0});
  EXPECT_DOUBLE_EQ(c.a, 5);
  EXPECT_DOUBLE_EQ(c.b, 5);
  const Ellipse e = from_edge_drawing({10, 20, 0, 4, 9, 30});
  EXPECT_DOUBLE_EQ(e.a, 9);
  EXPECT_DOUBLE_EQ(e.b, 4);
  EXPECT_NEAR(e.theta * 180 / std::numbers::pi, -60, 1e-9);  // 30 + 90, folded into (-90, 90]
}

// GIVEN two circles of radius r whose centres are d apart WHEN their overlap is counted THEN it is
// the closed form's (the lens area over the union) within 1 %.
TEST(PhotoEval, OverlapOfTwoCirclesMatchesTheClosedForm) {
  const double r = 10;
  for (const double d : {0.0, 2.0, 5.0, 10.0, 15.0}) {
    const double lens = 2 * r * r * std::acos(d / (2 * r)) - 0.5 * d * std::sqrt(4 * r * r - d * d);
    const double expected = lens / (2 * std::numbers::pi * r * r - lens);
    EXPECT_NEAR(ellipse_iou(make(50, 50, r, r, 0), make(50 + d, 50, r, r, 0)), expected, 0.01) << d;
  }
  EXPECT_EQ(ellipse_iou(make(0, 0, 5, 5, 0), make(30, 0, 5, 5, 0)), 0.0);
  // A needle-thin ellipse across a large one: bounded work, a small overlap.
  const double needle = ellipse_iou(make(0, 0, 2000, 1e-3, 0), make(0, 0, 50, 50, 0));
  EXPECT_GE(needle, 0.0);
  EXPECT_LT(needle, 0.01);
  // The same ellipse described with its axes swapped and turned by 90 degrees.
  EXPECT_NEAR(ellipse_iou(make(0, 0, 20, 8, 10), make(0, 0, 8, 20, 100)), 1.0, 0.01);
  // A 90-degree turn of a 2:1 ellipse: intersection 4 atan(1/2) a b over pi a b + the rest.
  const double inter = 4 * 20 * 10 * std::atan(0.5);
  EXPECT_NEAR(ellipse_iou(make(0, 0, 20, 10, 0), make(0, 0, 20, 10, 90)),
              inter / (2 * std::numbers::pi * 200 - inter), 0.01);
}

// GIVEN two labelled ellipses and three detections (one on the first, a near-duplicate of it, one
// elsewhere) WHEN matched THEN one is true and two are false: a truth ellipse counts once.
TEST(PhotoEval, EachTruthEllipseIsMatchedOnce) {
  const std::vector<Ellipse> truth = {make(50, 50, 20, 10, 0), make(150, 50, 15, 15, 0)};
  const std::vector<Ellipse> found = {make(51, 50, 20, 10, 2), make(50, 50, 20, 10, 0),
                                      make(100, 120, 10, 5, 0)};
  std::vector<int> f2t;
  const MatchCount m = match_ellipses(truth, found, 0.8, &f2t);
  EXPECT_EQ(m.truth, 2);
  EXPECT_EQ(m.found, 3);
  EXPECT_EQ(m.true_pos, 1);
  EXPECT_EQ(m.false_pos, 2);
  ASSERT_EQ(f2t.size(), 3u);
  EXPECT_EQ(f2t[1], 0);  // the exact one wins
  EXPECT_EQ(f2t[0], -1);
  EXPECT_EQ(f2t[2], -1);
  // The one elsewhere on an ignored structure: neither found nor false.
  const MatchCount mi = match_ellipses(truth, found, 0.8, &f2t, {make(100.5, 120, 10, 5, 1)});
  EXPECT_EQ(mi.true_pos, 1);
  EXPECT_EQ(mi.false_pos, 1);
  EXPECT_EQ(mi.ignored, 1);
  EXPECT_EQ(f2t[2], -2);
}

std::string write_temp(const std::string& name, const std::string& text) {
  const auto p = std::filesystem::temp_directory_path() / name;
  std::ofstream(p) << text;
  return p.string();
}

// GIVEN truth files, good and broken WHEN loaded THEN the good one gives its ellipses (a >= b,
// theta in radians), each broken one a one-line error that names the file.
TEST(PhotoEval, TruthFilesLoadOrGiveOneLineErrors) {
  const std::string good = write_temp("alight_photo_truth_good.yaml", R"(source_dir: /tmp
min_iou: 0.75
images:
  - file: a.png
    note: two coins
    ellipses:
      - [10, 20, 8, 5, 30]
      - [40, 20, 6, 6, 0]
    ignore:
      - [70, 20, 3, 2, 0]
  - file: b.png
)");
  auto set = load_photo_truth(good);
  ASSERT_TRUE(set.ok()) << set.error();
  EXPECT_EQ(set->source_dir, "/tmp");
  EXPECT_DOUBLE_EQ(set->min_iou, 0.75);
  ASSERT_EQ(set->images.size(), 2u);
  ASSERT_EQ(set->images[0].ellipses.size(), 2u);
  EXPECT_NEAR(set->images[0].ellipses[0].theta, 30 * std::numbers::pi / 180, 1e-12);
  EXPECT_EQ(set->images[0].ignore.size(), 1u);
  EXPECT_TRUE(set->images[1].ellipses.empty());

  const std::vector<std::pair<std::string, std::string>> broken = {
      {"images: [{file: a.png, ellipses: [[1, 2, 3, 4, 0]]}]", "a >= b"},
      {"images: [{file: a.png, ellipses: [[1, 2, 3]]}]", "[cx, cy, a, b, theta_deg]"},
      {"images: [{file: a.png, colour: red}]", "unknown key 'colour'"},
      {"images: [{file: a.png}, {file: a.png}]", "listed twice"},
      {"min_iou: 2\nimages: []", "min_iou"},
      {"images: {a: 1", "not YAML"},
  };
  for (const auto& [text, what] : broken) {
    auto r = load_photo_truth(write_temp("alight_photo_truth_bad.yaml", text));
    ASSERT_FALSE(r.ok()) << text;
    EXPECT_NE(r.error().find(what), std::string::npos) << r.error();
    EXPECT_NE(r.error().find("alight_photo_truth_bad.yaml"), std::string::npos) << r.error();
    EXPECT_EQ(r.error().find('\n'), std::string::npos) << r.error();
  }
  auto missing = load_photo_truth("/nonexistent/truth.yaml");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().find("cannot open"), std::string::npos);
}

// GIVEN the shipped labels WHEN loaded THEN they parse, every image has a note, and the pictures
// with ellipses hold the 25 labelled at the time of writing (a change must be deliberate).
TEST(PhotoEval, TheShippedLabelsLoad) {
  const struct {
    const char* file;
    size_t images;
    int ellipses;
  } sets[] = {{"opencv_samples.yaml", 21, 25}, {"skimage_samples.yaml", 13, 39}};
  for (const auto& expected : sets) {
    auto set = load_photo_truth(std::string(ALIGHT_DATA_DIR) + "/photos/" + expected.file);
    ASSERT_TRUE(set.ok()) << set.error();
    int ellipses = 0;
    for (const PhotoTruth& t : set->images) {
      EXPECT_FALSE(t.note.empty()) << t.file;
      ellipses += int(t.ellipses.size());
    }
    EXPECT_EQ(set->images.size(), expected.images) << expected.file;
    EXPECT_EQ(ellipses, expected.ellipses) << expected.file;
    EXPECT_DOUBLE_EQ(set->min_iou, 0.8);
  }
}

TEST(PhotoEval, OcclusionScenesAreDeterministicAndTheirVisibilityIsWhatIsDrawn) {
  const OcclusionScene a = occlusion_scene(1234), b = occlusion_scene(1234);
  ASSERT_EQ(a.image.type(), CV_8UC1);
  EXPECT_EQ(a.image.size(), cv::Size(640, 360));
  EXPECT_EQ(cv::norm(a.image, b.image, cv::NORM_INF), 0.0);
  ASSERT_EQ(a.ellipses.size(), b.ellipses.size());
  int scenes_with_hidden_outlines = 0;
  for (unsigned seed = 1; seed <= 20; ++seed) {
    const OcclusionScene sc = occlusion_scene(seed);
    ASSERT_GE(sc.ellipses.size(), 4u);
    ASSERT_LE(sc.ellipses.size(), 9u);
    ASSERT_EQ(sc.visible.size(), sc.ellipses.size());
    // Independently: paint each ellipse's index in drawing order (no antialiasing) and read the
    // label just inside each outline (at 0.9 of its size: the 2 px margin of the visibility rule
    // is within it for b >= 10 px). A point reads its own label iff no later ellipse covers it.
    cv::Mat labels(360, 640, CV_8UC1, cv::Scalar(255));
    for (size_t i = 0; i < sc.ellipses.size(); ++i) {
      const Ellipse& e = sc.ellipses[i];
      cv::ellipse(
          labels,
          cv::RotatedRect(cv::Point2f(float(e.cx), float(e.cy)),
                          cv::Size2f(float(2 * e.a), float(2 * e.b)), float(e.theta * 180 / M_PI)),
          cv::Scalar(double(i)), cv::FILLED);
    }
    bool hidden = false;
    for (size_t i = 0; i < sc.ellipses.size(); ++i) {
      const Ellipse& e = sc.ellipses[i];
      const double c = std::cos(e.theta), s = std::sin(e.theta);
      int own = 0, n = 0;
      for (int k = 0; k < 180; ++k) {
        const double t = 2 * M_PI * k / 180;
        const double u = 0.9 * e.a * std::cos(t), w = 0.9 * e.b * std::sin(t);
        const int x = int(std::lround(e.cx + c * u - s * w)),
                  y = int(std::lround(e.cy + s * u + c * w));
        ++n;
        own += x >= 2 && y >= 2 && x < 638 && y < 358 && labels.at<uint8_t>(y, x) == int(i);
      }
      EXPECT_NEAR(sc.visible[i], double(own) / n, 0.15) << "seed " << seed << " ellipse " << i;
      hidden |= sc.visible[i] < 0.9;
    }
    scenes_with_hidden_outlines += hidden;
  }
  EXPECT_GE(scenes_with_hidden_outlines, 10);  // the scenes do test partial outlines
}

// Two detectors on the synthetic piles of seeds 1000-1039 (IoU >= 0.8): per detector, the
// outlines visible >= 60 % found and the false ellipses; and how many such outlines there are.
struct PileCounts {
  int truth = 0, found[2] = {}, false_pos[2] = {};
};
PileCounts count_on_piles(EllipseDetector& first, EllipseDetector& second) {
  PileCounts c;
  for (unsigned seed = 1000; seed < 1040; ++seed) {
    const OcclusionScene sc = occlusion_scene(seed);
    for (double v : sc.visible) c.truth += v >= 0.6;
    for (int d = 0; d < 2; ++d) {
      std::vector<int> f2t;
      match_ellipses(sc.ellipses, (d == 0 ? first : second).detect(sc.image), 0.8, &f2t);
      for (int t : f2t) {
        if (t < 0)
          ++c.false_pos[d];
        else
          c.found[d] += sc.visible[size_t(t)] >= 0.6;
      }
    }
  }
  return c;
}

// The loose completion round (EllipseParams::completion_loose_band) on the synthetic piles: it
// joins outline pieces that the strict band missed (40 scenes: of the 179 outlines visible
// >= 60 %, 122 found with it and 118 without; 12 false ones either way).
TEST(PhotoEval, TheLooseCompletionFindsBrokenOutlinesOfOcclusionScenes) {
  // At the grouping's gap of 20 px (the default's 30 px joins some of those pieces itself: 118 ->
  // 121 then).
  EllipseParams base;
  base.group_max_gap_px = 20.0;
  EllipseDetector strict{base}, loose{loose_completion(base)};
  const auto [truth, found, false_pos] = count_on_piles(strict, loose);
  EXPECT_EQ(truth, 179);
  EXPECT_GE(found[1], found[0] + 4) << found[0] << " -> " << found[1];
  EXPECT_LE(false_pos[1], false_pos[0] + 1) << false_pos[0] << " -> " << false_pos[1];
}

// Single-segment arcs (EllipseParams::single_arc_min_px) on the synthetic piles: where texture
// breaks a large outline into pieces of one Douglas-Peucker segment each, those pieces still
// count as arcs (40 scenes: of the 179 outlines visible >= 60 %, 118 found with them and 115
// without; 12 false ones either way).
TEST(PhotoEval, SingleSegmentArcsFindLargeOutlinesBrokenByTexture) {
  EllipseParams off;
  off.single_arc_min_px = 0;
  EllipseDetector without{off}, with{EllipseParams{}};
  const auto [truth, found, false_pos] = count_on_piles(without, with);
  EXPECT_GE(found[1], found[0] + 2) << found[0] << " -> " << found[1];
  EXPECT_LE(false_pos[1], false_pos[0] + 1) << false_pos[0] << " -> " << false_pos[1];
}

}  // namespace
}  // namespace alight::eval
