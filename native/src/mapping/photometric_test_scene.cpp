#include "mapping/photometric_test_scene.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include <opencv2/imgproc.hpp>

namespace semtwin::mapping::testing {

namespace {
const std::string kReference = std::string(SEMTWIN_SOURCE_DIR) + "/scenes/hitachi_s4500.json";
}  // namespace

PhotometricScene::PhotometricScene()
    : setup(load_setup(kReference)),
      marker(MarkerModel::from_setup(setup)),
      camera(geometry::Camera::from_matrix(setup.camera.K())),
      reference{geometry::rotation_from_vector(Eigen::Vector3d(2.1, 0.4, -0.3)), Eigen::Vector3d(1.5, -2, 101)} {}

Drawing PhotometricScene::draw(const geometry::Pose& pose, double noise, unsigned seed) const {
  return draw_marker(marker, camera, pose, setup.camera.width, setup.camera.height, noise, seed, 8);
}

MarkerSurface PhotometricScene::surface() const {
  const Drawing d = draw(reference);
  MarkerSurfaceOptions options;
  options.render_response = ToneResponse::linear_response();
  return sample_marker_surface(to_gray(d.image), std::vector<std::uint8_t>(d.mask.datastart, d.mask.dataend), marker,
                               camera, reference, options);
}

GrayImage PhotometricScene::capture(const geometry::Pose& pose, double blur, double noise, unsigned seed,
                                    double blur_y, double gain_per_100px, double gamma) const {
  cv::Mat linear = draw(pose).image / 255.0;
  if (blur > 0) cv::GaussianBlur(linear, linear, cv::Size(0, 0), blur, blur_y < 0 ? blur : blur_y);
  linear = 0.8 * linear + 0.03;
  if (gain_per_100px != 0)
    for (int x = 0; x < linear.cols; ++x) linear.col(x) *= 1 + gain_per_100px * (x - camera.cx) / 100.0;
  cv::Mat noisy(linear.size(), CV_32F);
  cv::RNG rng(seed);
  rng.fill(noisy, cv::RNG::NORMAL, 0, noise);
  cv::Mat encoded;
  cv::pow(cv::max(linear, 0.0), gamma, encoded);
  encoded = cv::min(cv::max((encoded + noisy) * 255.0, 0.0), 255.0);
  cv::Mat quantised;  // 8 bits, as the camera's digitiser gives
  encoded.convertTo(quantised, CV_8U);
  quantised.convertTo(encoded, CV_32F);
  return to_gray(encoded);
}

geometry::Pose PhotometricScene::moved(double mm, double deg) const {
  return {geometry::rotation_from_vector(Eigen::Vector3d(0.3, -0.5, 0.8).normalized() * deg * M_PI / 180) * reference.R,
          reference.t + Eigen::Vector3d(0.6, -0.3, 0.75).normalized() * mm};
}

PhotometricProblem::PhotometricProblem(const PhotometricScene& scene, const GrayImage& image,
                                       const geometry::Pose& start, const PhotometricOptions& o)
    : surface(scene.surface()),
      options(o),
      camera(scene.camera),
      components(surface, o.anisotropic_blur),
      terms(surface.size(), components.groups().size()) {
  using namespace photometric;
  const std::string window_message = frame_window(surface, image, camera, start, options, window);
  if (!window_message.empty()) throw std::runtime_error(window_message);
  frame.emplace(image, window, surface, options);
  map.emplace(window, camera);
  const bool anisotropic = options.anisotropic_blur && surface.anisotropy.size() == surface.values.size();
  bounds = model_bounds(surface, options, anisotropic);
  model = starting_model(start, bounds, *frame, options, surface.groups);
  const std::string brightness = initial_brightness(components, frame->image, window, surface.size(), options, model);
  if (!brightness.empty()) throw std::runtime_error(brightness);
}

void PhotometricProblem::linearise() {
  photometric::linearise_pixels(surface, components, camera, *frame, window, *map, model, terms);
}

PhotometricOptions gamma_camera() {
  PhotometricOptions o;
  o.frame_response = ToneResponse::power(0.45);
  o.response_exponent = true;
  return o;
}

}  // namespace semtwin::mapping::testing
