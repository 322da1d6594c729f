#include "mapping/photometric_acceptance.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>

#include "mapping/photometric_projection.hpp"

namespace semtwin::mapping::photometric {

namespace {
constexpr double kPi = 3.14159265358979323846;
}  // namespace

std::string acceptance(const MarkerSurface& surface, SurfaceComponents& components, const geometry::Camera& camera,
                       const FrameWindow& w, const GainMap& map, const SurfaceModel& model, const PixelTerms& terms,
                       const PhotometricOptions& options, double& shift_px) {
  for (std::size_t i = 0; i < surface.size(); ++i) {
    const Eigen::Vector3d c = model.pose * surface.marker_xyz[i];
    if (c.z() > 0) shift_px = std::max(shift_px, (project(camera, c) - w.start[i]).norm());
  }
  if (shift_px > options.max_shift_px)
    return "the alignment moved the marker " + std::to_string(shift_px) + " px from its start";
  components.set_variance(model.variance);
  double sm = 0, sf = 0, smm = 0, sff = 0, smf = 0;
  int m = 0;
  for (std::size_t i = 0; i < surface.size(); ++i) {
    if (!terms.used[i]) continue;
    double shade = 0;
    for (int e = components.first(i); e < components.first(i + 1); ++e) {
      const Component c = components.at(e);
      shade += model.gain[components.group(e)] * (c.value + model.anisotropy * c.anisotropy);
    }
    const double value = model.offset + model.spread(map.across[i], map.radial[i]) * shade;
    const double f = value + terms.raw_residual[i];
    sm += value, sf += f, smm += value * value, sff += f * f, smf += value * f, ++m;
  }
  const double vm = smm - sm * sm / m, vf = sff - sf * sf / m;
  const double correlation = vm > 0 && vf > 0 ? (smf - sm * sf / m) / std::sqrt(vm * vf) : 0.0;
  if (correlation < options.min_correlation)
    return "the frame does not look like the marker where it should be (correlation " + std::to_string(correlation) +
           ")";
  return {};
}

Eigen::Matrix<double, 6, 6> pose_covariance(const Eigen::MatrixXd& normal, const PixelTerms& terms,
                                            double smoothing_sigma_px) {
  const int parameters = static_cast<int>(normal.rows());
  const Eigen::MatrixXd inverse = normal.inverse();
  const double noise_area = 4 * kPi * smoothing_sigma_px * smoothing_sigma_px;
  double fit = 0;
  for (std::size_t i = 0; i < terms.used.size(); ++i)
    if (terms.used[i]) fit += terms.rows[i].residual * terms.rows[i].residual;
  Eigen::Matrix<double, 6, 6> cov =
      fit / std::max(terms.count - parameters, 1) * noise_area * inverse.topLeftCorner<6, 6>();
  const double deg = 180.0 / kPi;
  cov.topRows<3>() *= deg;
  cov.leftCols<3>() *= deg;
  return cov;
}

}  // namespace semtwin::mapping::photometric
