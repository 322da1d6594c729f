#include "mapping/test_drawing.hpp"

#include <algorithm>

#include <opencv2/imgproc.hpp>

namespace semtwin::mapping::testing {

Drawing draw_marker(const MarkerModel& marker, const geometry::Camera& camera, const geometry::Pose& camera_from_marker,
                    int width, int height, double noise_sigma, unsigned seed, int supersampling) {
  // A fixed, smooth random texture: the chamber's background.
  cv::RNG texture_rng(12345);
  cv::Mat background(height / 8 + 1, width / 8 + 1, CV_32F);
  texture_rng.fill(background, cv::RNG::UNIFORM, 30, 110);
  // Drawn at kScale times the resolution and averaged down: true area coverage at the edges, so
  // that a sub-pixel move of the marker moves its edges by as much.
  const int kScale = supersampling;
  cv::resize(background, background, cv::Size(width * kScale, height * kScale), 0, 0, cv::INTER_CUBIC);
  cv::Mat fine = background;
  cv::Mat fine_mask = cv::Mat::zeros(height * kScale, width * kScale, CV_8U);

  struct Face {
    std::vector<cv::Point> polygon;
    double depth;
    bool plate;
    float grey;
  };
  std::vector<Face> faces;
  const geometry::Pose marker_from_camera = camera_from_marker.inverse();
  const int shift = 3;  // fillPoly's fractional bits: 1/8 of a fine pixel
  for (std::size_t b = 0; b < marker.boxes().size(); ++b) {
    const MarkerBox& box = marker.boxes()[b];
    for (int axis = 0; axis < 3; ++axis)
      for (int side = 0; side < 2; ++side) {
        Eigen::Vector3d normal = Eigen::Vector3d::Zero();
        normal[axis] = side ? 1 : -1;
        const double offset = side ? box.upper[axis] : box.lower[axis];
        const int u = (axis + 1) % 3, v = (axis + 2) % 3;
        std::vector<Eigen::Vector3d> corners;
        for (int k = 0; k < 4; ++k) {
          Eigen::Vector3d p;
          p[axis] = offset;
          p[u] = (k == 1 || k == 2) ? box.upper[u] : box.lower[u];
          p[v] = (k >= 2) ? box.upper[v] : box.lower[v];
          corners.push_back(p);
        }
        const Eigen::Vector3d centre = (corners[0] + corners[2]) / 2;
        if (normal.dot(marker_from_camera.t - centre) <= 0) continue;  // faces away
        Face f;
        f.depth = (camera_from_marker * centre).norm();
        const bool plate = b == 0;
        f.plate = plate;
        f.grey = axis == 2 ? (plate ? 25.0f : 215.0f) : (plate ? 60.0f : float(120 + 40 * axis + 20 * side));
        for (const Eigen::Vector3d& p : corners) {
          const Eigen::Vector3d c = camera_from_marker * p;
          const Eigen::Vector2d px = camera.pixel(Eigen::Vector2d(c.x() / c.z(), c.y() / c.z()));
          // Pixel centres at integers in both images: a pixel x spans fine pixels around kScale (x + 0.5) - 0.5.
          const double fx = kScale * (px.x() + 0.5) - 0.5, fy = kScale * (px.y() + 0.5) - 0.5;
          f.polygon.emplace_back(int(std::lround(fx * (1 << shift))), int(std::lround(fy * (1 << shift))));
        }
        faces.push_back(f);
      }
  }
  // The plate first: seen from above it, the cubes standing on it are always in front (sorting
  // by face centres alone would let the plate's large top face hide the far cubes). The cubes are
  // alike and apart, so among them the farther face centre is the farther face.
  std::sort(faces.begin(), faces.end(), [](const Face& a, const Face& b) {
    if (a.plate != b.plate) return a.plate;
    return a.depth > b.depth;
  });
  for (const Face& f : faces) {
    cv::fillPoly(fine, std::vector<std::vector<cv::Point>>{f.polygon}, cv::Scalar(f.grey), cv::LINE_8, shift);
    cv::fillPoly(fine_mask, std::vector<std::vector<cv::Point>>{f.polygon}, cv::Scalar(255), cv::LINE_8, shift);
  }
  Drawing d;
  cv::resize(fine, d.image, cv::Size(width, height), 0, 0, cv::INTER_AREA);
  cv::resize(fine_mask, d.mask, cv::Size(width, height), 0, 0, cv::INTER_AREA);
  cv::threshold(d.mask, d.mask, 127, 255, cv::THRESH_BINARY);
  if (noise_sigma > 0) {
    cv::Mat noise(height, width, CV_32F);
    cv::RNG rng(seed);
    rng.fill(noise, cv::RNG::NORMAL, 0, noise_sigma);
    d.image += noise;
  }
  cv::GaussianBlur(d.image, d.image, cv::Size(0, 0), 0.6);
  cv::max(d.image, 0, d.image);
  cv::min(d.image, 255, d.image);
  return d;
}

GrayImage to_gray(const cv::Mat& image) {
  GrayImage g(image.cols, image.rows);
  for (int y = 0; y < image.rows; ++y)
    for (int x = 0; x < image.cols; ++x) g.at(x, y) = image.at<float>(y, x);
  return g;
}

namespace {
Setup drawn_setup() {
  Setup setup = load_setup(std::string(SEMTWIN_SOURCE_DIR) + "/scenes/hitachi_s4500.json");
  setup.camera.response = ToneResponse::srgb();
  return setup;
}
}  // namespace

DrawnRig::DrawnRig()
    : setup(drawn_setup()),
      tree(setup),
      marker(MarkerModel::from_setup(setup)),
      camera(geometry::Camera::from_matrix(setup.camera.K())) {}

geometry::Pose DrawnRig::camera_from_marker(const Configuration& q) const {
  const Eigen::Isometry3d t = tree.camera_from_frame("marker", q);
  return {t.linear(), t.translation()};
}

Drawing DrawnRig::picture(const Configuration& q, double noise, unsigned seed, int supersampling) const {
  return draw_marker(marker, camera, camera_from_marker(q), setup.camera.width, setup.camera.height, noise, seed,
                     supersampling);
}

GrayImage DrawnRig::frame(const Configuration& q, double noise, unsigned seed, int supersampling) const {
  return to_gray(picture(q, noise, seed, supersampling).image);
}

ReferenceMap DrawnRig::map_at(const Configuration& q, double noise, unsigned seed, int supersampling) const {
  const Drawing d = picture(q, noise, seed, supersampling);
  return build_reference_map(to_gray(d.image), std::vector<std::uint8_t>(d.mask.datastart, d.mask.dataend), marker,
                             camera, camera_from_marker(q));
}

VirtualView DrawnRig::view(const Configuration& q, double noise, unsigned seed) const {
  const Drawing d = picture(q, noise, seed);
  return {to_gray(d.image), std::vector<std::uint8_t>(d.mask.datastart, d.mask.dataend)};
}

ReferenceMap DrawnRig::map_of(const VirtualView& view, const Configuration& q) const {
  return build_reference_map(view.image, view.marker_mask, marker, camera, camera_from_marker(q));
}

Configuration DrawnRig::at(const std::map<std::string, double>& values) const {
  return tree.quantised(tree.with(tree.home(), values));
}

}  // namespace semtwin::mapping::testing
