#include "mapping/marker_model.hpp"

#include <gtest/gtest.h>

#include "core/error.hpp"
#include "kinematics/kinematic_tree.hpp"

namespace semtwin::mapping {
namespace {

const std::string kReference = std::string(SEMTWIN_SOURCE_DIR) + "/scenes/hitachi_s4500.json";

geometry::Camera reference_camera(const Setup& s) { return geometry::Camera::from_matrix(s.camera.K()); }

TEST(MarkerModel, FromTheSetupIsThePlateAndItsCubes) {
  const semtwin::Setup s = load_setup(kReference);
  const MarkerModel m = MarkerModel::from_setup(s);
  ASSERT_EQ(m.boxes().size(), 10u);
  EXPECT_NEAR(m.boxes()[0].lower.z(), -1.96, 1e-12);
  EXPECT_NEAR(m.boxes()[0].upper.z(), 0.0, 1e-12);
  EXPECT_NEAR(m.boxes()[1].upper.z(), 1.0, 1e-12);
  EXPECT_EQ(m.corners().size(), 80u);
}

TEST(MarkerModel, RaysHitTheFaceTheyShouldAndTopsShareAPlane) {
  const semtwin::Setup s = load_setup(kReference);
  const MarkerModel m = MarkerModel::from_setup(s);
  const geometry::Camera cam = reference_camera(s);
  // Looking straight down from 100 mm above the marker's centre.
  geometry::Pose camera_from_marker;
  camera_from_marker.R = Eigen::Vector3d(1, -1, -1).asDiagonal();
  camera_from_marker.t = Eigen::Vector3d(0, 0, 100);
  auto pixel_of = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d c = camera_from_marker * p;
    return cam.pixel(Eigen::Vector2d(c.x() / c.z(), c.y() / c.z()));
  };
  const auto centre_cube = m.raycast(cam, camera_from_marker, pixel_of({0, 0, 1}));
  ASSERT_TRUE(centre_cube);
  EXPECT_LT((centre_cube->point - Eigen::Vector3d(0, 0, 1)).norm(), 1e-9);
  const auto corner_cube = m.raycast(cam, camera_from_marker, pixel_of({2.2, -1.8, 1}));
  ASSERT_TRUE(corner_cube);
  EXPECT_EQ(corner_cube->plane, centre_cube->plane);  // every cube top lies in z = 1
  const auto gap = m.raycast(cam, camera_from_marker, pixel_of({1.0, 0.0, 0.0}));  // between two cubes
  ASSERT_TRUE(gap);
  EXPECT_NEAR(gap->point.z(), 0.0, 1e-9);
  EXPECT_NE(gap->plane, centre_cube->plane);
  EXPECT_FALSE(m.raycast(cam, camera_from_marker, pixel_of({7.0, 0.0, 0.0})));  // beside the plate
  EXPECT_EQ(m.in_plane(centre_cube->plane, {1.5, -2.5, 1.0}), Eigen::Vector2d(1.5, -2.5));
}

TEST(MarkerModel, RefusesAMarkerThatIsNotMadeOfAlignedBoxes) {
  std::string text = R"({
    "name": "t", "bodies": [{"name": "chamber"}, {"name": "m", "shapes": [{"type": "sphere", "radius": 1}]}],
    "joints": [{"name": "m.x", "type": "prismatic", "parent": "chamber", "child": "m", "axis": [1, 0, 0],
                "limits": [0, 1], "step": 0.001}],
    "camera": {"pose": {"eye": [0, 0, 50], "target": [0, 0, 0], "up": [0, 1, 0]}, "resolution": [64, 48],
               "focal_length_mm": 5, "pixel_pitch_mm": 0.01, "frame_rate_hz": 25},
    "marker": {"body": "m", "plate": [4, 4, 1], "cubes": {"rows": 1, "cols": 1, "size": 1}}})";
  EXPECT_THROW(MarkerModel::from_setup(parse_setup(text)), InvalidInput);
}

}  // namespace
}  // namespace semtwin::mapping
