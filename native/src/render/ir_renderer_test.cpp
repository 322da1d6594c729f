#include "render/ir_renderer.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.hpp"
#include "mapping/frame_mapper.hpp"
#include "mapping/marker_model.hpp"

namespace semtwin::render {
namespace {

const std::string kReference = std::string(SEMTWIN_SOURCE_DIR) + "/scenes/hitachi_s4500.json";
// A Cycles render of the same set-up at home (16 samples, 8 bits; tests/data/README.md).
const std::string kCyclesHome = std::string(SEMTWIN_SOURCE_DIR) + "/tests/data/marker_render_604x576.png";

double srgb_to_linear(double v) { return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4); }

geometry::Pose camera_from_marker(const KinematicTree& tree, const Configuration& q) {
  const Eigen::Isometry3d t = tree.camera_from_frame("marker", q);
  return {t.linear(), t.translation()};
}

TEST(IrRenderer, ItsMarkerMaskIsWhereTheMarkersBoxesAreSeen) {
  const semtwin::Setup setup = load_setup(kReference);
  const IrRenderer renderer(setup);
  const Configuration home = renderer.kinematics().home();
  const IrRender view = renderer.render_marker_box(home);
  const mapping::MarkerModel marker = mapping::MarkerModel::from_setup(setup);
  const geometry::Camera camera = geometry::Camera::from_matrix(setup.camera.K());
  const geometry::Pose pose = camera_from_marker(renderer.kinematics(), home);
  int on_marker = 0, masked = 0, masked_off_marker = 0;
  for (int y = view.region.y0; y < view.region.y1; ++y)
    for (int x = view.region.x0; x < view.region.x1; ++x) {
      const bool hit = marker.raycast(camera, pose, {x, y}).has_value();
      const bool m = view.marker_mask[static_cast<std::size_t>(y) * setup.camera.width + x] != 0;
      on_marker += hit;
      masked += m;
      masked_off_marker += m && !hit;
    }
  EXPECT_GT(on_marker, 5000);
  EXPECT_EQ(masked_off_marker, 0);
  // What is not masked of the marker is behind something else (the probes' tips hang over it).
  EXPECT_GT(masked, 0.95 * on_marker);
  // Outside the box the picture is black, as the twin's marker-only Cycles renders.
  EXPECT_EQ(view.image.at(0, 0), 0.0f);
  EXPECT_EQ(view.image.at(view.region.x1, view.region.y1), 0.0f);
}

TEST(IrRenderer, LightFallsOffWithTheSquareOfItsDistance) {
  semtwin::Setup setup = load_setup(kReference);
  setup.lights.resize(1);
  setup.lights[0].type = LightType::Point;
  setup.lights[0].size_mm = 0.01;
  setup.lights[0].body = "chamber";
  setup.lights[0].power_w = 0.001;  // dim: nothing saturates
  const Configuration home = KinematicTree(setup).home();
  const Eigen::Vector3d marker_at = KinematicTree(setup).chamber_from_frame("marker", home).translation();
  // Towards the camera: the camera sees the marker, so nothing lies between (the column and the
  // detector would shadow other directions).
  const Eigen::Vector3d direction =
      (KinematicTree(setup).chamber_from_camera(home).translation() - marker_at).normalized();
  // A pixel on a cube's top that the marker shows (the probes' tips hang over parts of it).
  const mapping::MarkerModel marker = mapping::MarkerModel::from_setup(setup);
  const geometry::Camera camera = geometry::Camera::from_matrix(setup.camera.K());
  const KinematicTree tree(setup);
  const geometry::Pose pose = camera_from_marker(tree, home);
  IrRenderOptions direct_only;
  direct_only.bounce_samples = 0;  // light bounced off the surroundings falls off otherwise
  const auto box = IrRenderer(setup, direct_only).marker_box(home, 0);
  ASSERT_TRUE(box);
  const IrRender probe = IrRenderer(setup, direct_only).render(home, *box);
  Eigen::Vector2i pixel(-1, -1);
  Eigen::Vector3d seen;
  for (int y = box->y0 + 3; y < box->y1 - 3 && pixel.x() < 0; ++y)
    for (int x = box->x0 + 3; x < box->x1 - 3 && pixel.x() < 0; ++x) {
      bool inside = true;  // the pixel and its neighbours on one cube top: no edge within the filter
      for (int dy = -2; dy <= 2; ++dy)
        for (int dx = -2; dx <= 2; ++dx) {
          const auto hit = marker.raycast(camera, pose, {x + dx, y + dy});
          inside = inside && hit && std::abs(hit->point.z() - setup.marker.cube_size) < 1e-9 &&
                   probe.marker_mask[static_cast<std::size_t>(y + dy) * setup.camera.width + x + dx];
        }
      if (inside) pixel = {x, y}, seen = marker.raycast(camera, pose, {x, y})->point;
    }
  ASSERT_GE(pixel.x(), 0);
  const Eigen::Vector3d seen_chamber = tree.chamber_from_frame("marker", home) * seen;
  const Eigen::Vector3d up = tree.chamber_from_frame("marker", home).linear().col(2);  // the cube top's normal
  double radiance[2], distance[2], cosine[2];
  for (int k = 0; k < 2; ++k) {
    setup.lights[0].body_from_light = Eigen::Isometry3d::Identity();
    setup.lights[0].body_from_light.translation() = marker_at + (k ? 60.0 : 30.0) * direction;
    const Eigen::Vector3d to_light = setup.lights[0].body_from_light.translation() - seen_chamber;
    distance[k] = to_light.norm();
    cosine[k] = up.dot(to_light) / distance[k];
    const IrRenderer renderer(setup, direct_only);
    const IrRender view = renderer.render(home, {pixel.x() - 1, pixel.y() - 1, pixel.x() + 2, pixel.y() + 2});
    radiance[k] = srgb_to_linear(view.image.at(pixel.x(), pixel.y()) / 255.0);
  }
  ASSERT_GT(radiance[1], 0);
  // Irradiance falls with the square of the distance, times the cosine of incidence (the gloss,
  // 4 % of the light at most here, changes a little with the direction too: 3 % allowed).
  const double expected = std::pow(distance[1] / distance[0], 2) * cosine[0] / cosine[1];
  EXPECT_NEAR(radiance[0] / radiance[1], expected, 0.03 * expected) << radiance[0] << " " << radiance[1];
}

TEST(IrRenderer, AgreesWithCyclesOnTheMarkersRadianceAndShape) {
  const semtwin::Setup setup = load_setup(kReference);
  const IrRenderer renderer(setup);
  const IrRender view = renderer.render_marker_box(renderer.kinematics().home());
  const GrayImage cycles = read_gray_image(kCyclesHome);
  double native_sum = 0, cycles_sum = 0, nn = 0, cc = 0, nc = 0;
  int n = 0;
  for (int y = view.region.y0; y < view.region.y1; ++y)
    for (int x = view.region.x0; x < view.region.x1; ++x) {
      if (!view.marker_mask[static_cast<std::size_t>(y) * setup.camera.width + x]) continue;
      const double a = srgb_to_linear(view.image.at(x, y) / 255.0), b = srgb_to_linear(cycles.at(x, y) / 255.0);
      native_sum += a, cycles_sum += b, nn += a * a, cc += b * b, nc += a * b, ++n;
    }
  // Cycles' light units: the mean radiance on the marker within 20 % (measured: 0.875).
  EXPECT_NEAR(cycles_sum / native_sum, 1.0, 0.2);
  const double correlation = (nc - native_sum * cycles_sum / n) /
                             std::sqrt((nn - native_sum * native_sum / n) * (cc - cycles_sum * cycles_sum / n));
  EXPECT_GT(correlation, 0.9);
}

TEST(IrRenderer, ItsRotatedBounceIsTheFixedPatternsLightWithoutItsPattern) {
  // Both estimate the same bounce integral: the marker's mean radiance agrees; the rotated one is
  // the same render every time (a hash, no clock), and it differs pixel by pixel (its shifts).
  const semtwin::Setup setup = load_setup(kReference);
  IrRenderOptions rotated;
  rotated.bounce_rotation = true;
  const IrRenderer fixed_renderer(setup), rotated_renderer(setup, rotated);
  const Configuration home = fixed_renderer.kinematics().home();
  const IrRender a = fixed_renderer.render_marker_box(home), b = rotated_renderer.render_marker_box(home),
                 c = rotated_renderer.render_marker_box(home);
  double sum_a = 0, sum_b = 0;
  int n = 0, differ = 0;
  for (int y = a.region.y0; y < a.region.y1; ++y)
    for (int x = a.region.x0; x < a.region.x1; ++x) {
      ASSERT_EQ(b.image.at(x, y), c.image.at(x, y));
      if (!a.marker_mask[static_cast<std::size_t>(y) * setup.camera.width + x]) continue;
      sum_a += srgb_to_linear(a.image.at(x, y) / 255.0), sum_b += srgb_to_linear(b.image.at(x, y) / 255.0), ++n;
      differ += a.image.at(x, y) != b.image.at(x, y);
    }
  ASSERT_GT(n, 1000);
  EXPECT_NEAR(sum_b / sum_a, 1.0, 0.01);
  EXPECT_GT(differ, n / 20);
}

TEST(IrRenderer, ItsReferenceMapsACyclesFrameToTheStagesPose) {
  // The twin's reference rendered natively; the frame by Cycles (another renderer, with its own
  // noise): the mapper must still find home.
  const semtwin::Setup setup = load_setup(kReference);
  const IrRenderer renderer(setup);
  const KinematicTree& tree = renderer.kinematics();
  const Configuration home = tree.home();
  const IrRender view = renderer.render_marker_box(home);
  const geometry::Camera camera = geometry::Camera::from_matrix(setup.camera.K());
  mapping::ReferenceMapOptions ro;
  ro.surf.hessian_threshold = 4.0;
  semtwin::Setup srgb = setup;
  srgb.camera.response = ToneResponse::srgb();  // the Cycles frame is the render itself, sRGB
  mapping::FrameMapper mapper(srgb,
                              mapping::build_reference_map(view.image, view.marker_mask,
                                                           mapping::MarkerModel::from_setup(setup), camera,
                                                           camera_from_marker(tree, home), ro),
                              home);
  const mapping::FrameResult r = mapper.process(read_gray_image(kCyclesHome));
  ASSERT_NE(r.status, mapping::FrameStatus::lost) << r.message;
  const double error_um = 1000 * (tree.chamber_from_frame("marker", r.joints).translation() -
                                  tree.chamber_from_frame("marker", home).translation()).norm();
  RecordProperty("error_um", std::to_string(error_um));
  EXPECT_LT(error_um, 60.0);  // measured 0 um; Cycles references: 16-76 um on single frames
  EXPECT_TRUE(r.photometric_message.empty()) << r.photometric_message;
}

TEST(IrRenderer, RefusesBadConfigurationsRegionsAndOptions) {
  const semtwin::Setup setup = load_setup(kReference);
  const IrRenderer renderer(setup);
  Configuration q = renderer.kinematics().home();
  q[renderer.kinematics().joint_index("stage.z")] = 1.0;  // limits [3, 28]
  EXPECT_THROW(renderer.render_marker_box(q), InvalidInput);
  EXPECT_THROW(renderer.render(renderer.kinematics().home(), {0, 0, 700, 10}), InvalidInput);
  EXPECT_THROW(renderer.render(renderer.kinematics().home(), {10, 10, 10, 20}), InvalidInput);
  IrRenderOptions bad;
  bad.pixel_samples = 0;
  EXPECT_THROW(IrRenderer(setup, bad), InvalidInput);
}

}  // namespace
}  // namespace semtwin::render
