#include "mapping/photometric_model.hpp"

#include <algorithm>

#include "mapping/bicubic_sampling.hpp"
#include "mapping/photometric_projection.hpp"

namespace semtwin::mapping::photometric {

ModelBounds model_bounds(const MarkerSurface& surface, const PhotometricOptions& options, bool anisotropic) {
  ModelBounds bounds;
  bounds.max_variance = (surface.levels - 1) * surface.blur_step_px2;
  bounds.max_anisotropy = anisotropic ? std::max(options.max_anisotropy_px2, 0.0) : 0.0;
  return bounds;
}

SurfaceModel starting_model(const geometry::Pose& initial, const ModelBounds& bounds, const ResponseFrame& frame,
                            const PhotometricOptions& options, int groups) {
  SurfaceModel model;
  model.pose = initial;
  model.response = frame.prior;
  model.variance = std::clamp(options.initial_blur_px * options.initial_blur_px, 0.0, bounds.max_variance);
  model.anisotropy = std::clamp(options.initial_anisotropy_px2, -bounds.max_anisotropy, bounds.max_anisotropy);
  model.gain.resize(groups);
  return model;
}

std::string initial_brightness(SurfaceComponents& components, const cv::Mat& image, const FrameWindow& w,
                               std::size_t n, const PhotometricOptions& options, SurfaceModel& model) {
  components.set_variance(model.variance);
  double st = 0, sf = 0, stt = 0, stf = 0;
  int m = 0;
  for (std::size_t i = 0; i < n; ++i) {
    float f;
    if (!sample(image, w.start[i].x() - w.x0, w.start[i].y() - w.y0, f)) continue;
    double t = 0;
    for (int e = components.first(i); e < components.first(i + 1); ++e) t += components.at(e).value;
    st += t, sf += f, stt += t * t, stf += t * f, ++m;
  }
  if (m < options.min_pixels) return "only " + std::to_string(m) + " textured marker pixels fall in the frame";
  const double var = stt - st * st / m;
  if (!(var > 1e-12 * m)) return "the reference's marker has no contrast";
  model.gain.setConstant((stf - st * sf / m) / var);
  model.offset = (sf - model.gain[0] * st) / m;
  return {};
}

void linearise_pixels(const MarkerSurface& surface, SurfaceComponents& components, const geometry::Camera& camera,
                      const ResponseFrame& frame, const FrameWindow& w, const GainMap& map,
                      const SurfaceModel& model, PixelTerms& terms) {
  const std::size_t n = surface.size();
  const geometry::Pose& pose = model.pose;
  terms.count = 0;
  components.set_variance(model.variance);
  // Projections first, in a loop of their own: each is a chain of divisions that the sampling
  // waits on, and in one long loop body the processor could not overlap one pixel's chain with
  // the next pixel's work.
  for (std::size_t i = 0; i < n; ++i) {
    terms.points[i] = pose * surface.marker_xyz[i];
    if (terms.points[i].z() > 0) terms.pixels[i] = project(camera, terms.points[i]);
  }
  for (std::size_t i = 0; i < n; ++i) {
    terms.used[i] = 0;
    const Eigen::Vector3d& p = terms.points[i];
    if (p.z() <= 0) continue;
    const Eigen::Vector2d& u = terms.pixels[i];
    float f, fx, fy;
    const double x = u.x() - w.x0, y = u.y() - w.y0;
    if (!sample_with_gradient(frame.image, x, y, f, fx, fy)) continue;
    double shade = 0, blur_slope = 0, anisotropy_slope = 0;
    for (int e = components.first(i); e < components.first(i + 1); ++e) {
      const int g = components.group(e);
      Component c = components.at(e);
      // The component blurred further by (anisotropy, -anisotropy) along (x, y), to first order.
      c.value += model.anisotropy * c.anisotropy;
      shade += model.gain[g] * c.value;
      blur_slope += model.gain[g] * c.slope;
      anisotropy_slope += model.gain[g] * c.anisotropy;
      terms.component[e] = c.value;
    }
    const double spread = model.spread(map.across[i], map.radial[i]);
    const double value = model.offset + spread * shade;
    for (int e = components.first(i); e < components.first(i + 1); ++e) terms.component[e] *= spread;
    blur_slope *= spread;
    anisotropy_slope *= spread;
    float response_slope = 0;
    if (frame.fitted) sample(frame.slope, x, y, response_slope);
    PixelLinearisation& row = terms.rows[i];
    row.residual = f - value;
    terms.brightness[i] = value;
    terms.raw_residual[i] = row.residual;
    // d(pixel)/d(camera point), then the perturbation R <- exp(w) R, t <- t + v (refine_pose's):
    // dp = w x (R X) + v.
    // Written out in scalars: Eigen's small temporaries here were stored in halves and reloaded
    // whole, a store-forwarding stall per pixel.
    const double iz = 1.0 / p.z();
    const double du0 = camera.fx * iz * fx, du1 = camera.fy * iz * fy;
    const double du2 = -camera.fx * p.x() * iz * iz * fx + -camera.fy * p.y() * iz * iz * fy;
    const double rx = p.x() - pose.t.x(), ry = p.y() - pose.t.y(), rz = p.z() - pose.t.z();  // R X
    double* j = row.jacobian;
    j[0] = ry * du2 - rz * du1;  // du . (w x RX) = w . (RX x du)
    j[1] = rz * du0 - rx * du2;
    j[2] = rx * du1 - ry * du0;
    j[3] = du0, j[4] = du1, j[5] = du2;
    j[kBlur] = -blur_slope;
    j[kAnisotropy] = -anisotropy_slope;
    j[kOffset] = -1;
    j[kSlopeX] = -map.across[i].x() * shade;
    j[kSlopeY] = -map.across[i].y() * shade;
    j[kFalloff] = -map.radial[i] * shade;
    j[kResponse] = response_slope;
    terms.used[i] = 1;
    ++terms.count;
  }
}

}  // namespace semtwin::mapping::photometric
