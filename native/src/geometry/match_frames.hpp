// Whether a homography agrees with a match's feature frames (the scale and orientation SURF and
// SIFT measure at each feature). H's local map at a match, its Jacobian J at the source point,
// must turn the source feature's orientation into the destination's and scale it by the
// features' scale ratio. Both detectors take the orientation from the image gradients, which map
// as covectors: the source orientation g1 becomes J^-T g1, not J g1 (on Oxford graf 1->5 with SURF
// the 12 matches within 3 px of the true H are 3-7 degrees off J^-T g1, 40-53 off J g1). The scale
// is compared with sqrt det J. A point-only test cannot tell a wrong match that lands near a wrong
// model from a right one; the wrong match's frame usually disagrees with that model.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <vector>

namespace semtwin::geometry {

// Per match i (one entry per correspondence): the destination feature's scale over the source
// feature's, and each feature's orientation in radians in its own image (measured from +x towards
// +y, as cv::KeyPoint::angle and semtwin::Feature::angle, in degrees there).
struct MatchFrames {
  Eigen::VectorXd scale_ratio;
  Eigen::VectorXd src_angle;
  Eigen::VectorXd dst_angle;
};

// The frames of the matches in a working order and frame (normalised coordinates: dst units per
// src unit change the scale ratio by kd / ks), with the tolerances, ready for the test below.
struct FrameColumns {
  std::vector<double> c1, s1, c2, s2, r2;  // cos, sin of both orientations; squared scale ratio
  double cos2_tol = 0;                     // squared cos of the largest angle between J^-T g1 and g2
  double k2 = 0;                           // squared largest factor between sqrt det J and the ratio
  bool empty() const { return c1.empty(); }
};

// The frames in the matches' own order, for normalised frames scaled by ks (src) and kd (dst)
// units per pixel.
FrameColumns frame_columns(const MatchFrames& f, double ks, double kd, double angle_tolerance_deg,
                           double scale_tolerance);

// The same frames in the order `order` (order[k] = the match at position k).
FrameColumns reordered(const FrameColumns& f, const std::vector<int>& order);

// The test itself, branch-free so that a loop over the matches vectorises. h: H row-major,
// det_h = det H, (px, py) = H applied to the source point, iw = 1 / w its depth's inverse (w > 0),
// the match's entries of FrameColumns (c1, s1, c2, s2, r2) and its tolerances.
// w J = [h0 - px h6, h1 - px h7; h3 - py h6, h4 - py h7] = [j00 j01; j10 j11], det J = det H / w^3,
// and J^-T g is along (j11 g_x - j10 g_y, j00 g_y - j01 g_x) where det J > 0 (which the scale
// test asks for).
inline bool frame_agrees(const double h[9], double det_h, double px, double py, double iw, double c1, double s1,
                         double c2, double s2, double r2, double cos2_tol, double k2) {
  const double j00 = h[0] - px * h[6], j01 = h[1] - px * h[7], j10 = h[3] - py * h[6], j11 = h[4] - py * h[7];
  const double a = j11 * c1 - j10 * s1, b = j00 * s1 - j01 * c1;
  const double dot = a * c2 + b * s2;
  const bool turned = (dot > 0) & (dot * dot > cos2_tol * (a * a + b * b));
  const double det = det_h * iw * iw * iw;
  const bool scaled = (r2 < k2 * det) & (det < k2 * r2);
  return turned & scaled;
}

// The same for match k at the source point (x, y) under H (det_h = det H); false behind the camera.
bool frame_agrees(const Eigen::Matrix3d& H, double det_h, double x, double y, const FrameColumns& f, std::size_t k);


// Each match's own similarity (the rotation from its source to its destination feature and the
// scale ratio), to tell which matches can be on one plane with a given match: under a homography
// they vary smoothly across the image. (Oxford graf 1->5, SURF: the 12 matches on the true H turn
// by -26..24 degrees and scale by 0.45..1.2; 15 % of the others are within 30 degrees and a
// factor 1.7 of their median.) Used to draw minimal samples that can be all inliers.
struct MatchSimilarities {
  std::vector<double> c, s, r;    // cos, sin of dst_angle - src_angle; the scale ratio
  double cos_tol = 0, k = 0;      // two matches agree within this angle and factor
  double angle_tol = 0;           // the angle in radians
  std::vector<int> by_turn;       // the matches in increasing order of their turn
  std::vector<double> turn;       // their turns (radians, in [-pi, pi]), in that order
  bool empty() const { return c.empty(); }
  bool agree(int i, int j) const {
    return c[i] * c[j] + s[i] * s[j] > cos_tol && r[i] < k * r[j] && r[j] < k * r[i];
  }
  // The matches whose turn is within the angle of match i's: by_turn[(first + m) % n] for
  // m = 0 .. count - 1 (count >= 1: i itself).
  void turn_window(int i, int* first, int* count) const;
};

// From the frames' columns in the matches' own order (no trigonometry again: it was a third of
// the time per call on pairs with 2000 matches).
MatchSimilarities match_similarities(const FrameColumns& f, double angle_tolerance_deg, double scale_tolerance);

}  // namespace semtwin::geometry
