#include "mapping/patch_alignment.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <vector>

namespace semtwin::mapping {

namespace {

// Bilinear sample with its gradient; false outside the image (with a one-pixel border).
bool sample(const GrayImage& img, double x, double y, double* value, double* gx, double* gy) {
  if (x < 1 || y < 1 || x > img.width() - 2 || y > img.height() - 2) return false;
  const int x0 = int(x), y0 = int(y);
  const double fx = x - x0, fy = y - y0;
  const double a = img.at(x0, y0), b = img.at(x0 + 1, y0), c = img.at(x0, y0 + 1), d = img.at(x0 + 1, y0 + 1);
  *value = (1 - fy) * ((1 - fx) * a + fx * b) + fy * ((1 - fx) * c + fx * d);
  if (gx) {
    *gx = (1 - fy) * (b - a) + fy * (d - c);
    *gy = (1 - fx) * (c - a) + fx * (d - b);
  }
  return true;
}

}  // namespace

PatchAlignment align_patch(const GrayImage& templ, const Eigen::Vector2d& template_px, const GrayImage& target,
                           const Eigen::Vector2d& guess_px, const PatchAlignmentOptions& o) {
  PatchAlignment out;
  const int h = o.half_size, n = (2 * h + 1) * (2 * h + 1);
  std::vector<double> t(n);
  int k = 0;
  for (int dy = -h; dy <= h; ++dy)
    for (int dx = -h; dx <= h; ++dx, ++k)
      if (!sample(templ, template_px.x() + dx, template_px.y() + dy, &t[k], nullptr, nullptr)) return out;

  // Target(p + x) ~ gain * Template(x) + bias: solve for p, gain, bias by Gauss-Newton.
  Eigen::Vector2d p = guess_px;
  double gain = 1, bias = 0;
  Eigen::Matrix2d structure = Eigen::Matrix2d::Zero();
  for (int it = 0; it < o.max_iterations; ++it) {
    out.iterations = it + 1;
    Eigen::Matrix4d jtj = Eigen::Matrix4d::Zero();
    Eigen::Vector4d jtr = Eigen::Vector4d::Zero();
    k = 0;
    for (int dy = -h; dy <= h; ++dy)
      for (int dx = -h; dx <= h; ++dx, ++k) {
        double v, gx, gy;
        if (!sample(target, p.x() + dx, p.y() + dy, &v, &gx, &gy)) return out;
        const Eigen::Vector4d j(gx, gy, -t[k], -1.0);
        const double r = v - gain * t[k] - bias;
        jtj += j * j.transpose();
        jtr += j * r;
      }
    structure = jtj.topLeftCorner<2, 2>();
    const Eigen::Vector4d step = jtj.ldlt().solve(-jtr);
    if (!step.allFinite()) return out;
    p += step.head<2>();
    gain += step[2];
    bias += step[3];
    if ((p - guess_px).norm() > o.max_shift_px) return out;
    if (step.head<2>().norm() < o.tolerance_px) break;
  }
  // Judge the fit by normalised cross-correlation.
  double st = 0, sv = 0, stt = 0, svv = 0, stv = 0;
  k = 0;
  for (int dy = -h; dy <= h; ++dy)
    for (int dx = -h; dx <= h; ++dx, ++k) {
      double v;
      if (!sample(target, p.x() + dx, p.y() + dy, &v, nullptr, nullptr)) return out;
      st += t[k], sv += v, stt += t[k] * t[k], svv += v * v, stv += t[k] * v;
    }
  const double cov = stv - st * sv / n, vt = stt - st * st / n, vv = svv - sv * sv / n;
  out.correlation = (vt > 0 && vv > 0) ? cov / std::sqrt(vt * vv) : 0;
  out.target_px = p;
  const Eigen::Vector2d eig = Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(structure).eigenvalues();
  const bool well_posed = eig[1] > 0 && eig[0] >= o.min_eigen_ratio * eig[1];
  out.ok = out.correlation >= o.min_correlation && gain > 0 && well_posed;
  return out;
}

}  // namespace semtwin::mapping
