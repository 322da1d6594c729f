#include "mapping/marker_pose.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "mapping/test_drawing.hpp"

namespace semtwin::mapping {
namespace {

// The map's points where a known pose shows them, with 0.2 px of noise and two gross outliers.
struct Seen {
  std::vector<Feature> features;
  std::vector<Correspondence> list;
  geometry::Pose truth;
};

Seen seen_at(const testing::DrawnRig& rig, const geometry::Pose& truth) {
  static const ReferenceMap map = rig.map_at(rig.tree.home());  // the same rig in every test
  Seen s{{}, {}, truth};
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 0.2);
  for (const MapPoint& p : map.points) {
    const Eigen::Vector3d c = truth * p.marker_xyz;
    const Eigen::Vector2d px = rig.camera.pixel(Eigen::Vector2d(c.x() / c.z(), c.y() / c.z()));
    Feature f;
    f.x = px.x() + noise(rng);
    f.y = px.y() + noise(rng);
    s.list.push_back({static_cast<int>(s.features.size()), p.marker_xyz, p.plane, CorrespondenceSource::map});
    s.features.push_back(f);
  }
  s.features[1].x += 9;
  s.features[4].y -= 7;
  return s;
}

TEST(EstimateMarkerPose, RecoversThePoseAndDropsTheOutliers) {
  const testing::DrawnRig rig;
  const geometry::Pose truth = rig.camera_from_marker(rig.at({{"stage.x", 12.8}, {"stage.rz", 2.0}}));
  Seen s = seen_at(rig, truth);
  ASSERT_GE(s.list.size(), 20u);
  const MarkerPose pose =
      estimate_marker_pose(s.list, s.features, kept(s.list), {}, rig.camera, std::nullopt, 2.0, 8);
  ASSERT_TRUE(pose.ok) << pose.message;
  EXPECT_EQ(s.list[1].dropped, Dropped::reprojection);
  EXPECT_EQ(s.list[4].dropped, Dropped::reprojection);
  EXPECT_EQ(pose.inliers.size(), s.list.size() - 2);
  EXPECT_EQ(pose.points.object.cols(), static_cast<Eigen::Index>(pose.inliers.size()));
  // Across the line of sight the pose is tight; along it (a 10 mm marker at 100 mm) within the
  // spread its covariance reports.
  const Eigen::Vector3d error = pose.refined.pose.t - truth.t;
  EXPECT_LT(error.head<2>().norm(), 0.02);
  EXPECT_LT(std::abs(error.z()), 3 * std::sqrt(pose.refined.covariance(5, 5))) << error.transpose();
  EXPECT_LT(geometry::rotation_angle_deg(pose.refined.pose.R, truth.R), 0.3);
  EXPECT_LT(pose.refined.rms_px, 0.4);
}

TEST(EstimateMarkerPose, FailsWithAReasonOnTooFewPoints) {
  const testing::DrawnRig rig;
  Seen s = seen_at(rig, rig.camera_from_marker(rig.tree.home()));
  const MarkerPose few = estimate_marker_pose(s.list, s.features, {0, 2, 3}, {}, rig.camera, std::nullopt, 2.0, 8);
  EXPECT_FALSE(few.ok);
  EXPECT_NE(few.message.find("no pose"), std::string::npos) << few.message;
  std::vector<int> ten;
  for (int i = 0; i < 10; ++i) ten.push_back(i);
  const MarkerPose strict = estimate_marker_pose(s.list, s.features, ten, {}, rig.camera, std::nullopt, 2.0, 9);
  EXPECT_FALSE(strict.ok);  // two of the ten are outliers: 8 agree, 9 asked for
  EXPECT_NE(strict.message.find("only 8 points agree"), std::string::npos) << strict.message;
}

}  // namespace
}  // namespace semtwin::mapping
