#include "alight/perception/photo_eval.h"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/ximgproc.hpp>
#include <random>
#include <set>

namespace alight::eval {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

// An ellipse with a >= b and theta in (-pi/2, pi/2].
Ellipse normalised(double cx, double cy, double a, double b, double theta) {
  Ellipse e;
  e.cx = cx;
  e.cy = cy;
  if (b > a) {
    std::swap(a, b);
    theta += std::numbers::pi / 2;
  }
  theta = std::remainder(theta, std::numbers::pi);  // [-pi/2, pi/2]
  if (theta <= -std::numbers::pi / 2) theta += std::numbers::pi;
  e.a = a;
  e.b = b;
  e.theta = theta;
  return e;
}

// Half extents of the ellipse's axis-aligned bounding box.
cv::Point2d half_box(const Ellipse& e) {
  const double c = std::cos(e.theta), s = std::sin(e.theta);
  return {std::hypot(e.a * c, e.b * s), std::hypot(e.a * s, e.b * c)};
}

// Point-in-ellipse test with the rotation computed once.
struct InsideTest {
  explicit InsideTest(const Ellipse& e)
      : cx(e.cx),
        cy(e.cy),
        c(std::cos(e.theta)),
        s(std::sin(e.theta)),
        inv_a(1 / e.a),
        inv_b(1 / e.b) {}
  bool operator()(double x, double y) const {
    const double dx = x - cx, dy = y - cy;
    const double u = (c * dx + s * dy) * inv_a, v = (-s * dx + c * dy) * inv_b;
    return u * u + v * v <= 1.0;
  }
  double cx, cy, c, s, inv_a, inv_b;
};

}  // namespace

Result<PhotoSet> load_photo_truth(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    return make_error(fmt::format("{}: cannot open the truth file", path));
  } catch (const YAML::Exception& e) {
    return make_error(fmt::format("{}: not YAML: {}", path, e.what()));
  }
  auto bad = [&](const YAML::Node& n, const std::string& what) {
    const int line = n.Mark().line >= 0 ? n.Mark().line + 1 : 0;
    return make_error(fmt::format("{}:{}: {}", path, line, what));
  };
  if (!root.IsMap()) return bad(root, "expected a map with source_dir, min_iou and images");
  PhotoSet set;
  try {
    for (const auto& kv : root) {
      const std::string key = kv.first.as<std::string>();
      if (key != "source_dir" && key != "min_iou" && key != "images")
        return bad(kv.first, fmt::format("unknown key '{}'", key));
    }
    if (root["source_dir"]) set.source_dir = root["source_dir"].as<std::string>();
    if (root["min_iou"]) set.min_iou = root["min_iou"].as<double>();
    if (!(set.min_iou > 0 && set.min_iou <= 1))
      return bad(root["min_iou"], "min_iou must be in (0, 1]");
    const YAML::Node images = root["images"];
    if (!images || !images.IsSequence()) return bad(root, "'images' must be a list");
    std::set<std::string> seen;
    for (const YAML::Node& im : images) {
      if (!im.IsMap()) return bad(im, "each image must be a map with file, note and ellipses");
      for (const auto& kv : im) {
        const std::string key = kv.first.as<std::string>();
        if (key != "file" && key != "note" && key != "ellipses" && key != "ignore")
          return bad(kv.first, fmt::format("unknown key '{}'", key));
      }
      PhotoTruth t;
      if (!im["file"]) return bad(im, "an image without 'file'");
      t.file = im["file"].as<std::string>();
      if (!seen.insert(t.file).second)
        return bad(im["file"], fmt::format("{} is listed twice", t.file));
      if (im["note"]) t.note = im["note"].as<std::string>();
      for (auto [key, list] :
           {std::pair{"ellipses", &t.ellipses}, std::pair{"ignore", &t.ignore}}) {
        const YAML::Node es = im[key];
        if (!es) continue;
        if (!es.IsSequence())
          return bad(es, fmt::format("'{}' must be a list of [cx, cy, a, b, theta_deg]", key));
        for (const YAML::Node& e : es) {
          if (!e.IsSequence() || e.size() != 5)
            return bad(e, "an ellipse must be [cx, cy, a, b, theta_deg]");
          const double cx = e[0].as<double>(), cy = e[1].as<double>(), a = e[2].as<double>(),
                       b = e[3].as<double>(), th = e[4].as<double>();
          if (!(b > 0 && a >= b) || !std::isfinite(cx) || !std::isfinite(cy) || !std::isfinite(th))
            return bad(e, "an ellipse needs a >= b > 0 and finite values");
          list->push_back(normalised(cx, cy, a, b, th * kDegToRad));
        }
      }
      set.images.push_back(std::move(t));
    }
  } catch (const YAML::Exception& e) {
    return make_error(fmt::format("{}: {}", path, e.what()));
  }
  return set;
}

Ellipse from_edge_drawing(const cv::Vec6d& v) {
  return normalised(v[0], v[1], v[2] + v[3], v[2] + v[4], v[5] * kDegToRad);
}

std::vector<Ellipse> edge_drawing_ellipses(const cv::Mat& gray) {
  thread_local cv::Ptr<cv::ximgproc::EdgeDrawing> ed = cv::ximgproc::createEdgeDrawing();
  std::vector<cv::Vec6d> found;
  ed->detectEdges(gray);
  ed->detectEllipses(found);
  std::vector<Ellipse> out;
  out.reserve(found.size());
  for (const cv::Vec6d& v : found) out.push_back(from_edge_drawing(v));  // as found: all counted
  return out;
}

double ellipse_iou(const Ellipse& x, const Ellipse& y) {
  if (!(x.b > 0) || !(y.b > 0)) return 0.0;
  const cv::Point2d hx = half_box(x), hy = half_box(y);
  const double x0 = std::min(x.cx - hx.x, y.cx - hy.x), x1 = std::max(x.cx + hx.x, y.cx + hy.x);
  const double y0 = std::min(x.cy - hx.y, y.cy - hy.y), y1 = std::max(x.cy + hx.y, y.cy + hy.y);
  if (x.cx + hx.x < y.cx - hy.x || y.cx + hy.x < x.cx - hx.x || x.cy + hx.y < y.cy - hy.y ||
      y.cy + hy.y < x.cy - hx.y)
    return 0.0;
  // 20 samples across the smaller minor axis, but at most 400 along the box's longer side (a
  // degenerate, needle-thin detection must not take minutes).
  const double step = std::max(std::min(x.b, y.b) / 20.0, std::max(x1 - x0, y1 - y0) / 400.0);
  const InsideTest in_x_test(x), in_y_test(y);
  long both = 0, either = 0;
  for (double py = y0 + 0.5 * step; py < y1; py += step)
    for (double px = x0 + 0.5 * step; px < x1; px += step) {
      const bool in_x = in_x_test(px, py), in_y = in_y_test(px, py);
      both += in_x && in_y;
      either += in_x || in_y;
    }
  return either > 0 ? double(both) / double(either) : 0.0;
}

MatchCount match_ellipses(const std::vector<Ellipse>& truth, const std::vector<Ellipse>& found,
                          double min_iou, std::vector<int>* found_to_truth,
                          const std::vector<Ellipse>& ignore) {
  struct Pair {
    double iou;
    int t, f;
  };
  std::vector<Pair> pairs;
  for (int t = 0; t < int(truth.size()); ++t)
    for (int f = 0; f < int(found.size()); ++f) {
      // IoU <= the smaller area over the larger: most pairs need no count.
      const double at = truth[t].a * truth[t].b, af = found[f].a * found[f].b;
      if (!(std::min(at, af) >= min_iou * std::max(at, af))) continue;
      if (const double iou = ellipse_iou(truth[t], found[f]); iou >= min_iou)
        pairs.push_back({iou, t, f});
    }
  std::sort(pairs.begin(), pairs.end(), [](const Pair& p, const Pair& q) { return p.iou > q.iou; });
  std::vector<int> f2t(found.size(), -1), t2f(truth.size(), -1);
  for (const Pair& p : pairs)
    if (f2t[p.f] < 0 && t2f[p.t] < 0) {
      f2t[p.f] = p.t;
      t2f[p.t] = p.f;
    }
  for (int f = 0; f < int(found.size()); ++f)
    if (f2t[f] < 0)
      for (const Ellipse& q : ignore)
        if (ellipse_iou(q, found[f]) >= min_iou) {
          f2t[f] = -2;
          break;
        }
  MatchCount m;
  m.truth = int(truth.size());
  m.found = int(found.size());
  m.true_pos = int(std::count_if(t2f.begin(), t2f.end(), [](int f) { return f >= 0; }));
  m.false_pos = int(std::count(f2t.begin(), f2t.end(), -1));
  m.ignored = int(std::count(f2t.begin(), f2t.end(), -2));
  if (found_to_truth) *found_to_truth = std::move(f2t);
  return m;
}

OcclusionScene occlusion_scene(unsigned seed) {
  std::mt19937 rng(seed);
  auto U = [&](double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(rng);
  };
  constexpr int kW = 640, kH = 360;
  OcclusionScene sc;
  // Background: smooth clouds around mid-grey (std 30 grey levels, features of ~6 px and up).
  cv::Mat tex(kH / 6 + 1, kW / 6 + 1, CV_32F);
  cv::RNG(seed).fill(tex, cv::RNG::NORMAL, 128, 30);
  cv::resize(tex, tex, cv::Size(kW, kH), 0, 0, cv::INTER_CUBIC);
  tex.convertTo(sc.image, CV_8U);
  const int n = 4 + int(U(0, 6));
  constexpr int kShift = 4;
  for (int i = 0; i < n; ++i) {
    const double b = U(10, 70), a = b * U(1.0, 2.0);
    Ellipse e;
    e.cx = U(0, kW);
    e.cy = U(0, kH);
    e.a = a;
    e.b = b;
    e.theta = U(-1.5, 1.5);
    const double grey = U(0, 1) < 0.5 ? U(0, 90) : U(165, 255);
    cv::ellipse(sc.image, cv::Point(int(std::lround(e.cx * 16)), int(std::lround(e.cy * 16))),
                cv::Size(int(std::lround(e.a * 16)), int(std::lround(e.b * 16))),
                e.theta * 180.0 / M_PI, 0, 360, cv::Scalar(grey), cv::FILLED, cv::LINE_AA, kShift);
    sc.ellipses.push_back(e);
  }
  cv::GaussianBlur(sc.image, sc.image, cv::Size(0, 0), U(0.5, 1.5));
  cv::Mat noise(sc.image.size(), CV_16S), f;
  cv::RNG(seed + 7).fill(noise, cv::RNG::NORMAL, 0, U(1, 5));
  sc.image.convertTo(f, CV_16S);
  f += noise;
  f.convertTo(sc.image, CV_8U);
  std::vector<uchar> jpeg;
  cv::imencode(".jpg", sc.image, jpeg, {cv::IMWRITE_JPEG_QUALITY, int(U(60, 95))});
  sc.image = cv::imdecode(jpeg, cv::IMREAD_GRAYSCALE);
  for (size_t i = 0; i < sc.ellipses.size(); ++i) {
    const Ellipse& e = sc.ellipses[i];
    const double c = std::cos(e.theta), s = std::sin(e.theta);
    constexpr int kSamples = 180;
    int seen = 0;
    for (int k = 0; k < kSamples; ++k) {
      const double t = 2 * M_PI * k / kSamples, u = e.a * std::cos(t), w = e.b * std::sin(t);
      const double x = e.cx + c * u - s * w, y = e.cy + s * u + c * w;
      bool visible = x >= 2 && y >= 2 && x < kW - 2 && y < kH - 2;
      for (size_t j = i + 1; visible && j < sc.ellipses.size(); ++j) {
        const Ellipse& q = sc.ellipses[j];
        const double dx = x - q.cx, dy = y - q.cy, cq = std::cos(q.theta), sq = std::sin(q.theta);
        const double uu = (cq * dx + sq * dy) / (q.a + 2), vv = (-sq * dx + cq * dy) / (q.b + 2);
        visible = uu * uu + vv * vv >= 1;
      }
      seen += visible;
    }
    sc.visible.push_back(double(seen) / kSamples);
  }
  return sc;
}

}  // namespace alight::eval
