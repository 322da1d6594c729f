#include "geometry/match_frames.hpp"

#include <Eigen/LU>
#include <algorithm>

namespace semtwin::geometry {

FrameColumns frame_columns(const MatchFrames& f, double ks, double kd, double angle_tolerance_deg,
                           double scale_tolerance) {
  FrameColumns c;
  const Eigen::Index n = f.scale_ratio.size();
  c.c1.resize(n), c.s1.resize(n), c.c2.resize(n), c.s2.resize(n), c.r2.resize(n);
  const double unit = kd / ks;  // a src unit is 1 / ks px, and maps to ratio / ks dst px = ratio kd / ks dst units
  for (Eigen::Index i = 0; i < n; ++i) {
    ::sincos(f.src_angle(i), &c.s1[i], &c.c1[i]);  // one call for both: the trigonometry was 7 % of a call
    ::sincos(f.dst_angle(i), &c.s2[i], &c.c2[i]);
    const double r = f.scale_ratio(i) * unit;
    c.r2[i] = r * r;
  }
  const double cos_tol = std::cos(angle_tolerance_deg * M_PI / 180);
  c.cos2_tol = cos_tol * cos_tol;
  c.k2 = scale_tolerance * scale_tolerance;
  return c;
}

FrameColumns reordered(const FrameColumns& f, const std::vector<int>& order) {
  FrameColumns c = f;
  for (std::size_t k = 0; k < order.size(); ++k) {
    const int i = order[k];
    c.c1[k] = f.c1[i], c.s1[k] = f.s1[i], c.c2[k] = f.c2[i], c.s2[k] = f.s2[i], c.r2[k] = f.r2[i];
  }
  return c;
}

bool frame_agrees(const Eigen::Matrix3d& H, double det_h, double x, double y, const FrameColumns& f, std::size_t k) {
  const double w = H(2, 0) * x + H(2, 1) * y + H(2, 2);
  if (!(w > 0)) return false;
  const double iw = 1 / w;
  const double px = (H(0, 0) * x + H(0, 1) * y + H(0, 2)) * iw, py = (H(1, 0) * x + H(1, 1) * y + H(1, 2)) * iw;
  const double h[9] = {H(0, 0), H(0, 1), H(0, 2), H(1, 0), H(1, 1), H(1, 2), H(2, 0), H(2, 1), H(2, 2)};
  return frame_agrees(h, det_h, px, py, iw, f.c1[k], f.s1[k], f.c2[k], f.s2[k], f.r2[k], f.cos2_tol, f.k2);
}

MatchSimilarities match_similarities(const FrameColumns& f, double angle_tolerance_deg, double scale_tolerance) {
  MatchSimilarities m;
  const std::size_t n = f.c1.size();
  m.c.resize(n), m.s.resize(n), m.r.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    // cos and sin of dst_angle - src_angle; the ratio in any frame (a common factor cancels).
    m.c[i] = f.c2[i] * f.c1[i] + f.s2[i] * f.s1[i], m.s[i] = f.s2[i] * f.c1[i] - f.c2[i] * f.s1[i];
    m.r[i] = std::sqrt(f.r2[i]);
  }
  m.cos_tol = std::cos(angle_tolerance_deg * M_PI / 180);
  m.angle_tol = angle_tolerance_deg * M_PI / 180;
  m.k = scale_tolerance;
  m.by_turn.resize(n);
  std::vector<double> t(n);
  for (std::size_t i = 0; i < n; ++i) m.by_turn[i] = int(i), t[i] = std::atan2(m.s[i], m.c[i]);
  std::sort(m.by_turn.begin(), m.by_turn.end(), [&](int a, int b) { return t[a] < t[b]; });
  m.turn.resize(n);
  for (std::size_t p = 0; p < n; ++p) m.turn[p] = t[m.by_turn[p]];
  return m;
}

void MatchSimilarities::turn_window(int i, int* first, int* count) const {
  // On the circle: the turns from t - tol to t + tol, the range's start brought into [-pi, pi).
  const int n = int(turn.size());
  const double t = std::atan2(s[i], c[i]);
  double lo = t - angle_tol;
  if (lo < -M_PI) lo += 2 * M_PI;
  const double hi = lo + 2 * angle_tol;
  const int a = int(std::lower_bound(turn.begin(), turn.end(), lo) - turn.begin());
  const int b = hi <= M_PI ? int(std::upper_bound(turn.begin(), turn.end(), hi) - turn.begin())
                           : n + int(std::upper_bound(turn.begin(), turn.end(), hi - 2 * M_PI) - turn.begin());
  *first = a;
  *count = std::clamp(b - a, 1, n);
}

}  // namespace semtwin::geometry
