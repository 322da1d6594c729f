#include "features/evaluation.hpp"

#include <opencv2/features2d.hpp>
#include <Eigen/Geometry>
#include <algorithm>
#include <cfloat>
#include <cmath>
#include <fstream>
#include <limits>

#include "core/error.hpp"

namespace semtwin {

std::vector<cv::KeyPoint> to_keypoints(const std::vector<Feature>& features) {
  std::vector<cv::KeyPoint> out;
  out.reserve(features.size());
  for (const Feature& f : features) {
    out.emplace_back(static_cast<float>(f.x), static_cast<float>(f.y), static_cast<float>(7.5 * f.scale),
                     static_cast<float>(f.angle), f.response, f.octave, f.laplacian);
  }
  return out;
}

Eigen::Matrix3d read_homography(const std::string& path) {
  std::ifstream in(path);
  Eigen::Matrix3d h;
  for (int i = 0; i < 9; ++i) {
    if (!(in >> h(i / 3, i % 3))) throw Error("cannot read a 3x3 homography from '" + path + "'");
  }
  return h;
}

cv::Mat to_mat(const GrayImage& image) {
  cv::Mat m(image.height(), image.width(), CV_8U);
  for (int y = 0; y < image.height(); ++y)
    for (int x = 0; x < image.width(); ++x) m.at<std::uint8_t>(y, x) = cv::saturate_cast<std::uint8_t>(image.at(x, y));
  return m;
}

double repeatability_by_opencv(const GrayImage& image1, const GrayImage& image2, const Eigen::Matrix3d& h,
                               const std::vector<Feature>& features1, const std::vector<Feature>& features2) {
  std::vector<cv::KeyPoint> k1 = to_keypoints(features1), k2 = to_keypoints(features2);
  cv::Mat hm(3, 3, CV_64F);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) hm.at<double>(i, j) = h(i, j);
  float rep = 0;
  int correspondences = 0;
  cv::evaluateFeatureDetector(to_mat(image1), to_mat(image2), hm, &k1, &k2, rep, correspondences);
  return rep;
}

namespace {

// OpenCV's evaluation, reproduced. Every figure that decides a count is computed with the same
// operations, in the same order and the same types, as cv::evaluateFeatureDetector (OpenCV 4's
// features2d/src/evaluation.cpp): a region is the ellipse x^T [a b; b c] x < 1 about its centre.
struct Ellipse {
  cv::Point2f centre;
  double a = 1.0, b = 0.0, c = 1.0;
  float axis1 = 1.0f, axis2 = 1.0f;              // 1 / sqrt of the eigenvalues, smaller eigenvalue first
  float half_width = 1.0f, half_height = 1.0f;  // of the bounding box parallel to the axes
};

Ellipse make_ellipse(cv::Point2f centre, double a, double b, double c) {
  Ellipse e;
  e.centre = centre;
  e.a = a;
  e.b = b;
  e.c = c;
  const double det = a * c - b * b;
  // The eigenvalues, as the roots of x^2 - (a + c) x + det.
  const double q = -(a + c);
  double d = q * q - 4.0 * 1.0 * det;
  double x1, x2;
  if (d < 0) {
    x1 = x2 = 0;
  } else if (d > 0) {
    d = std::sqrt(d);
    const double s = 1 / (2 * 1.0);
    x1 = (-q - d) * s;
    x2 = (-q + d) * s;
    if (x1 > x2) std::swap(x1, x2);
  } else {
    x1 = x2 = -q / (2 * 1.0);
  }
  e.axis1 = static_cast<float>(1 / std::sqrt(x1));
  e.axis2 = static_cast<float>(1 / std::sqrt(x2));
  e.half_width = static_cast<float>(std::sqrt(c / det));
  e.half_height = static_cast<float>(std::sqrt(a / det));
  return e;
}

// A keypoint as a circle of radius size / 2.
Ellipse keypoint_ellipse(const cv::KeyPoint& k) {
  const float radius = k.size / 2;
  const float f = 1.f / (radius * radius);
  return make_ellipse(k.pt, f, 0, f);
}

// The ellipse through the homography linearised at its centre.
Ellipse project(const Ellipse& e, const cv::Mat_<double>& h) {
  const cv::Point2f p = e.centre;
  cv::Point2f centre(std::numeric_limits<float>::max(), std::numeric_limits<float>::max());
  const double z = h(2, 0) * p.x + h(2, 1) * p.y + h(2, 2);
  if (z) {
    const double w = 1. / z;
    centre = cv::Point2f(static_cast<float>((h(0, 0) * p.x + h(0, 1) * p.y + h(0, 2)) * w),
                         static_cast<float>((h(1, 0) * p.x + h(1, 1) * p.y + h(1, 2)) * w));
  }
  cv::Mat_<double> moments(2, 2), inverse;
  moments(0, 0) = e.a;
  moments(1, 0) = moments(0, 1) = e.b;
  moments(1, 1) = e.c;
  cv::invert(moments, inverse);
  cv::Mat_<double> jacobian(2, 2);
  const double p1 = h(0, 0) * p.x + h(0, 1) * p.y + h(0, 2), p2 = h(1, 0) * p.x + h(1, 1) * p.y + h(1, 2),
               p3 = h(2, 0) * p.x + h(2, 1) * p.y + h(2, 2), p3_2 = p3 * p3;
  if (p3) {
    jacobian(0, 0) = h(0, 0) / p3 - p1 * h(2, 0) / p3_2;
    jacobian(0, 1) = h(0, 1) / p3 - p1 * h(2, 1) / p3_2;
    jacobian(1, 0) = h(1, 0) / p3 - p2 * h(2, 0) / p3_2;
    jacobian(1, 1) = h(1, 1) / p3 - p2 * h(2, 1) / p3_2;
  } else {
    jacobian.setTo(cv::Scalar::all(std::numeric_limits<double>::max()));
  }
  cv::Mat_<double> projected;
  cv::invert(jacobian * inverse * jacobian.t(), projected);
  return make_ellipse(centre, projected(0, 0), projected(0, 1), projected(1, 1));
}

// The regions whose bounding box lies strictly inside the image.
std::vector<Ellipse> inside(const std::vector<Ellipse>& all, cv::Size size) {
  std::vector<Ellipse> kept;
  for (const Ellipse& e : all) {
    if (e.centre.x + e.half_width < size.width && e.centre.x - e.half_width > 0 &&
        e.centre.y + e.half_height < size.height && e.centre.y - e.half_height > 0) {
      kept.push_back(e);
    }
  }
  return kept;
}

// Bounds on how many points of a square grid of spacing h a convex region K holds. Each point's
// cell (the h x h square about its ideal place, disjoint from the others) lies within h / sqrt(2)
// of it; a point may sit up to `slack` off its ideal place (float sums), and the test that puts it
// inside may be off by as much again (float differences). So the cells of the points inside lie in
// K grown by delta = h / sqrt(2) + 2 slack, of area A + P delta + pi delta^2 (Steiner's formula),
// and every point of K shrunk by delta (area at least A - P delta) lies in the cell of a point
// inside: at most (A + P delta + pi delta^2) / h^2 points, at least (A - P delta) / h^2.
struct GridBounds {
  static constexpr double kPi = 3.14159265358979323846;
  double h, delta;
  double upper(double area, double perimeter) const {
    return (area + perimeter * delta + kPi * delta * delta) / (h * h);
  }
  double lower(double area, double perimeter) const { return (area - perimeter * delta) / (h * h); }
};

// An ellipse x^T [a b; b c] x < 1 scaled by `scale` (1 + 1e-9 or 1 - 1e-6: rounded the safe way,
// far beyond the double arithmetic's own error): semi-axes, area, a perimeter no smaller than its
// own (pi sqrt(2 (A^2 + B^2)) is at least an ellipse's), the half extents of its bounding box.
struct Shape {
  double major, minor, area, perimeter, half_width, half_height;
};

Shape shape(double a, double b, double c, double scale) {
  const double det = a * c - b * b;
  const double root = std::sqrt((a - c) * (a - c) + 4 * b * b);
  const double small = ((a + c) - root) / 2, large = ((a + c) + root) / 2;
  Shape s;
  s.major = scale / std::sqrt(std::max(small, 0.0));
  s.minor = scale / std::sqrt(large);
  s.area = GridBounds::kPi * scale * scale / std::sqrt(det);
  s.perimeter = GridBounds::kPi * std::sqrt(2 * (s.major * s.major + s.minor * s.minor));
  s.half_width = scale * std::sqrt(c / det);
  s.half_height = scale * std::sqrt(a / det);
  return s;
}

// The area of two discs' intersection (radii r1, r2, centres d apart).
double lens_area(double r1, double r2, double d) {
  const double pi = GridBounds::kPi;
  if (d >= r1 + r2) return 0.0;
  if (d <= std::abs(r1 - r2)) return pi * std::min(r1, r2) * std::min(r1, r2);
  const double c1 = std::clamp((d * d + r1 * r1 - r2 * r2) / (2 * d * r1), -1.0, 1.0);
  const double c2 = std::clamp((d * d + r2 * r2 - r1 * r1) / (2 * d * r2), -1.0, 1.0);
  const double k = (-d + r1 + r2) * (d + r1 - r2) * (d - r1 + r2) * (d + r1 + r2);
  return r1 * r1 * std::acos(c1) + r2 * r2 * std::acos(c2) - 0.5 * std::sqrt(std::max(k, 0.0));
}

// OpenCV's grid for two regions (s1 about the origin, s2 about diff): columns x = minx + i dr up to
// maxx, rows y = miny, miny + dr, ... <= maxy (a float sum). May at least `min_overlap` of the
// points inside either be inside both? False only where it is certain that they are not.
bool may_overlap(const Ellipse& s1, const Ellipse& s2, cv::Point2f diff, int minx, int maxx, int miny, int maxy,
                 float dr, float min_overlap) {
  const double h = dr;
  const double extent = std::max({std::abs(minx), std::abs(maxx), std::abs(miny), std::abs(maxy)}) + 2 * h;
  const double rows = (maxy - miny) / h + 2;
  // A float sum or difference is off by at most 2^-24 of the extent: the rows' sum drifts by at
  // most that once per row; a column's place and x - diff take two or three roundings. The float
  // e < 1 test is the exact ellipse to a relative 1e-7 (the 1e-6 shrink below covers it).
  const double slack = (rows + 8) * extent * std::ldexp(1.0, -23);
  const GridBounds grid{h, h * std::sqrt(0.5) + 2 * slack};
  const double grow = 1 + 1e-9, shrink = 1 - 1e-6;
  const Shape out1 = shape(s1.a, s1.b, s1.c, grow), out2 = shape(s2.a, s2.b, s2.c, grow);
  const Shape in1 = shape(s1.a, s1.b, s1.c, shrink), in2 = shape(s2.a, s2.b, s2.c, shrink);
  const double cx2 = diff.x, cy2 = diff.y, d = std::hypot(cx2, cy2);
  // Points inside both lie inside each ellipse, and inside the lens of their circumscribed discs
  // (grown by the points' slack).
  const double r1 = out1.major + 2 * slack, r2 = out2.major + 2 * slack;
  const double lens = lens_area(r1, r2, d);
  if (lens <= 0) return false;  // not one point inside both: OpenCV keeps no such pair
  const double both = std::min({grid.upper(out1.area, out1.perimeter), grid.upper(out2.area, out2.perimeter),
                                grid.upper(lens, 2 * GridBounds::kPi * std::min(r1, r2))});
  // Points inside each: the grid holds every point of the rectangle [minx, maxx - dr] x
  // [miny, maxy - dr] (less the slack); what of an ellipse lies outside it is at most its bounding
  // box's height (width) times how far it reaches past each side.
  const double x0 = minx + slack, x1 = maxx - h - slack, y0 = miny + slack, y1 = maxy - h - slack;
  auto held = [&](const Shape& in, const Shape& out, double cx, double cy) {
    const double past_x = std::max(0.0, cx + out.half_width - x1) + std::max(0.0, x0 - (cx - out.half_width));
    const double past_y = std::max(0.0, cy + out.half_height - y1) + std::max(0.0, y0 - (cy - out.half_height));
    return grid.lower(in.area - past_x * 2 * out.half_height - past_y * 2 * out.half_width, out.perimeter);
  };
  const double each = held(in1, out1, 0.0, 0.0) + held(in2, out2, cx2, cy2);
  // Kept: both / (n1 + n2 - both) >= min_overlap, so both >= m / (1 + m) (n1 + n2); m a little
  // under min_overlap for the float division's rounding.
  const double m = min_overlap * (1 - 1e-6);
  return both >= 1 && both >= m / (1 + m) * each;
}

struct Overlap {
  float overlap;
  int i1, i2;
};

// OpenCV's overlap of two regions: s1 about the origin, s2 about diff, counted on a grid over
// their bounding box with 50 steps across its shorter side. `min_overlap` < 0: always counted.
// Returns the overlap, or -1 where no point lies in both (or it was sure to stay under).
float overlap_of(const Ellipse& s1, const Ellipse& s2, cv::Point2f diff, float min_overlap,
                 std::vector<float>& y1, std::vector<float>& y2, std::vector<double>& z1, std::vector<double>& z2) {
  const float w1 = s1.half_width, h1 = s1.half_height, w2 = s2.half_width, h2 = s2.half_height;
  const int maxx = static_cast<int>(std::ceil(w1 > (diff.x + w2) ? w1 : (diff.x + w2)));
  const int minx = static_cast<int>(std::floor(-w1 < (diff.x - w2) ? -w1 : (diff.x - w2)));
  const int maxy = static_cast<int>(std::ceil(h1 > (diff.y + h2) ? h1 : (diff.y + h2)));
  const int miny = static_cast<int>(std::floor(-h1 < (diff.y - h2) ? -h1 : (diff.y - h2)));
  const int mina = (maxx - minx) < (maxy - miny) ? (maxx - minx) : (maxy - miny);
  const float dr = static_cast<float>(mina) / 50.f;
  const int columns = static_cast<int>(std::floor(static_cast<float>(maxx - minx) / dr)) + 1;
  // cv::evaluateFeatureDetector fails on these too.
  if (!(miny < maxy) || !(dr > FLT_EPSILON)) throw Error("repeatability: a region too small to measure");
  if (min_overlap >= 0 && !may_overlap(s1, s2, diff, minx, maxx, miny, maxy, dr, min_overlap)) return -1;
  y1.clear();
  y2.clear();
  z1.clear();
  z2.clear();
  for (float ry1 = static_cast<float>(miny); ry1 <= static_cast<float>(maxy); ry1 += dr) {
    const float ry2 = ry1 - diff.y;
    y1.push_back(ry1);
    y2.push_back(ry2);
    z1.push_back(s1.c * ry1 * ry1);
    z2.push_back(s2.c * ry2 * ry2);
  }
  const std::size_t rows = y1.size();
  int in_both = 0, in_either = 0;
  for (int i = 0; i < columns; ++i) {
    const float rx1 = minx + i * dr;
    const float rx2 = rx1 - diff.x;
    // e = a x x + 2 b x y + c y y, summed left to right as OpenCV does.
    const double x1 = s1.a * rx1 * rx1, b1 = 2 * s1.b * rx1;
    const double x2 = s2.a * rx2 * rx2, b2 = 2 * s2.b * rx2;
    for (std::size_t j = 0; j < rows; ++j) {
      const float e1 = static_cast<float>(x1 + b1 * y1[j] + z1[j]);
      const float e2 = static_cast<float>(x2 + b2 * y2[j] + z2[j]);
      const int inside1 = e1 < 1, inside2 = e2 < 1;
      in_both += inside1 & inside2;
      in_either += inside1 | inside2;
    }
  }
  if (in_both == 0) return -1;
  return static_cast<float>(in_both) / static_cast<float>(in_either);
}

}  // namespace

double repeatability(const GrayImage& image1, const GrayImage& /*image2*/, const Eigen::Matrix3d& h,
                     const std::vector<Feature>& features1, const std::vector<Feature>& features2) {
  // Image 2's size is not used: OpenCV only drops by it regions it does not look at again.
  // OpenCV would detect features of its own for an empty set (and has no detector to do it with).
  if (features1.empty() || features2.empty()) throw Error("repeatability: no features in one of the images");
  cv::Mat hm(3, 3, CV_64F);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) hm.at<double>(i, j) = h(i, j);
  cv::Mat h21;
  cv::invert(hm, h21);
  const cv::Mat_<double> to2(hm), to1(h21);
  const std::vector<cv::KeyPoint> k1 = to_keypoints(features1), k2 = to_keypoints(features2);
  // Image 1's regions, and image 2's carried into image 1, each kept where it lies inside.
  std::vector<Ellipse> r1, r2;
  for (const cv::KeyPoint& k : k1) r1.push_back(keypoint_ellipse(k));
  for (const cv::KeyPoint& k : k2) r2.push_back(project(keypoint_ellipse(k), to1));
  const cv::Size size1(image1.width(), image1.height());
  r1 = inside(r1, size1);
  r2 = inside(r2, size1);
  const std::size_t fewer = std::min(r1.size(), r2.size());

  // Image 2's regions by x, to find those near each of image 1's.
  std::vector<int> by_x(r2.size());
  for (std::size_t k = 0; k < r2.size(); ++k) by_x[k] = static_cast<int>(k);
  std::sort(by_x.begin(), by_x.end(), [&](int p, int q) { return r2[p].centre.x < r2[q].centre.x; });
  std::vector<float> xs(r2.size());
  for (std::size_t k = 0; k < r2.size(); ++k) xs[k] = r2[by_x[k]].centre.x;

  const float min_overlap = 1.f - 0.4f;
  std::vector<Overlap> overlaps;
  std::vector<int> near;
  std::vector<float> y1, y2;
  std::vector<double> z1, z2;
  for (std::size_t i1 = 0; i1 < r1.size(); ++i1) {
    const Ellipse& e1 = r1[i1];
    // OpenCV's pair test: centres closer than 4 radii; its overlap measured in a frame where
    // region 1 has radius 30.
    float max_dist = std::sqrt(e1.axis1 * e1.axis2);
    float fac = 30.f / max_dist;
    max_dist = max_dist * 4;
    fac = 1.f / (fac * fac);
    const Ellipse s1 = make_ellipse(e1.centre, fac * e1.a, fac * e1.b, fac * e1.c);
    // The candidates by x (a pixel wider than the test, which decides), in OpenCV's order.
    near.clear();
    const auto from = std::lower_bound(xs.begin(), xs.end(), e1.centre.x - max_dist - 1.0f);
    const auto to = std::upper_bound(xs.begin(), xs.end(), e1.centre.x + max_dist + 1.0f);
    for (auto it = from; it != to; ++it) near.push_back(by_x[it - xs.begin()]);
    std::sort(near.begin(), near.end());
    for (int i2 : near) {
      const Ellipse& e2 = r2[i2];
      const cv::Point2f diff = e2.centre - e1.centre;
      if (!(cv::norm(diff) < max_dist)) continue;
      const Ellipse s2 = make_ellipse(e2.centre, fac * e2.a, fac * e2.b, fac * e2.c);
      const float ov = overlap_of(s1, s2, diff, min_overlap, y1, y2, z1, z2);
      if (ov >= min_overlap) overlaps.push_back({ov, static_cast<int>(i1), i2});
    }
  }
  if (overlaps.empty()) return -1.0;
  // One-to-one: by decreasing overlap (the same sort on the same sequence as OpenCV's), each pair
  // kept unless one of its regions is already taken.
  std::sort(overlaps.begin(), overlaps.end(), [](const Overlap& p, const Overlap& q) { return p.overlap > q.overlap; });
  std::vector<char> taken1(r1.size(), 0), taken2(r2.size(), 0);
  int correspondences = 0;
  for (const Overlap& o : overlaps) {
    if (taken1[o.i1] || taken2[o.i2]) continue;
    taken1[o.i1] = taken2[o.i2] = 1;
    ++correspondences;
  }
  return fewer ? static_cast<float>(correspondences) / fewer : -1.0f;
}

int correct_matches(const std::vector<Feature>& features1, const std::vector<Feature>& features2,
                    const std::vector<Match>& matches, const Eigen::Matrix3d& h, double pixels) {
  int correct = 0;
  for (const Match& m : matches) {
    const Feature& a = features1[m.query];
    const Feature& b = features2[m.train];
    const Eigen::Vector3d p = h * Eigen::Vector3d(a.x, a.y, 1.0);
    if ((p.hnormalized() - Eigen::Vector2d(b.x, b.y)).norm() <= pixels) ++correct;
  }
  return correct;
}

}  // namespace semtwin
