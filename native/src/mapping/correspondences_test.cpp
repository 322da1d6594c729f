#include "mapping/correspondences.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "mapping/test_drawing.hpp"

namespace semtwin::mapping {
namespace {

Feature at(double x, double y) {
  Feature f;
  f.x = x;
  f.y = y;
  return f;
}

SurfFeatures features_at(const std::vector<Eigen::Vector2d>& px) {
  SurfFeatures s;
  for (const Eigen::Vector2d& p : px) s.features.push_back(at(p.x(), p.y()));
  s.descriptors = Descriptors::Zero(static_cast<Eigen::Index>(px.size()), 64);
  return s;
}

TEST(MergeMatches, PrefersTheMapAndNeverPairsOnePointTwice) {
  const SurfFeatures frame = features_at({{10, 10}, {20, 20}, {30, 30}, {40, 40}});
  ReferenceMap map;
  map.points = {{Eigen::Vector3d(1, 0, 0), 0}, {Eigen::Vector3d(2, 0, 0), 1}};
  TrackedFeatures previous;
  previous.features = features_at({{10, 13}, {20, 20}, {33, 34}});
  previous.points = {{Eigen::Vector3d(9, 9, 9), 2}, {Eigen::Vector3d(1, 0, 0), 0}, {Eigen::Vector3d(3, 0, 0), 2}};

  const Correspondences c = merge_matches(frame, map, {{0, 0, 0.f}}, previous, {{0, 0, 0.f}, {1, 1, 0.f}, {2, 2, 0.f}});
  ASSERT_EQ(c.list.size(), 2u);
  EXPECT_EQ(c.list[0].feature, 0);  // from the map, although the previous frame matched it too
  EXPECT_EQ(c.list[0].source, CorrespondenceSource::map);
  // Feature 1's previous point is the map's point of feature 0: left out.
  EXPECT_EQ(c.list[1].feature, 2);
  EXPECT_EQ(c.list[1].source, CorrespondenceSource::previous_frame);
  EXPECT_EQ(c.list[1].marker_xyz, Eigen::Vector3d(3, 0, 0));
  EXPECT_EQ(c.list[1].plane, 2);
  EXPECT_NEAR(c.moved_px[0], 3.0, 1e-12);   // moved is recorded for every previous match
  EXPECT_NEAR(c.moved_px[2], 5.0, 1e-12);
  EXPECT_TRUE(std::isnan(c.moved_px[3]));
}

TEST(DropStaticPoints, DropsWhatStaysPutOnlyWhileTheMarkerMoves) {
  Correspondences c;
  for (int i = 0; i < 5; ++i) c.list.push_back({i, Eigen::Vector3d(i, 0, 0), 0, CorrespondenceSource::map});
  c.moved_px = {2.0, 2.5, 3.0, 0.1, std::nan("")};
  Correspondences still = c;
  drop_static_points(c, 0.25, 1.0);
  EXPECT_EQ(c.list[3].dropped, Dropped::static_point);
  EXPECT_EQ(kept(c.list), (std::vector<int>{0, 1, 2, 4}));

  still.moved_px = {0.1, 0.2, 0.1, 0.1, std::nan("")};  // the marker stands still too
  drop_static_points(still, 0.25, 1.0);
  EXPECT_EQ(kept(still.list).size(), 5u);
}

TEST(DropOutsideOutline, KeepsPointsWithinTheMarginOfTheOutline) {
  const std::vector<Feature> f{at(50, 50), at(103, 50), at(120, 50)};
  std::vector<Correspondence> list;
  for (int i = 0; i < 3; ++i) list.push_back({i, Eigen::Vector3d(i, 0, 0), 0, CorrespondenceSource::map});
  drop_outside_outline(list, f, {{0, 0}, {100, 0}, {100, 100}, {0, 100}}, 5.0);
  EXPECT_EQ(list[0].dropped, Dropped::kept);
  EXPECT_EQ(list[1].dropped, Dropped::kept);  // 3 px out, within the 5 px margin
  EXPECT_EQ(list[2].dropped, Dropped::outside_marker);
  std::vector<Correspondence> unchanged = list;
  unchanged[2].dropped = Dropped::kept;
  drop_outside_outline(unchanged, f, {}, 5.0);  // no outline: nothing to test against
  EXPECT_EQ(kept(unchanged).size(), 3u);
}

TEST(DropOffPlane, DropsAPointOffItsPlanesHomographyAndReturnsTheLargestPlane) {
  const testing::DrawnRig rig;
  const ReferenceMap map = rig.map_at(rig.tree.home());
  std::vector<Feature> features;
  std::vector<Correspondence> list;
  std::map<int, int> per_plane;
  for (const MapPoint& p : map.points) {  // each map point where the map's own pose shows it
    const Eigen::Vector3d c = map.camera_from_marker * p.marker_xyz;
    const Eigen::Vector2d px = rig.camera.pixel(Eigen::Vector2d(c.x() / c.z(), c.y() / c.z()));
    list.push_back({static_cast<int>(features.size()), p.marker_xyz, p.plane, CorrespondenceSource::map});
    features.push_back(at(px.x(), px.y()));
    ++per_plane[p.plane];
  }
  int biggest = -1;
  for (const auto& [plane, n] : per_plane)
    if (biggest < 0 || n > per_plane[biggest]) biggest = plane;
  ASSERT_GE(per_plane[biggest], 8);
  int moved = -1;
  for (std::size_t i = 0; i < list.size() && moved < 0; ++i)
    if (list[i].plane == biggest) moved = static_cast<int>(i);
  features[list[moved].feature].x += 12;  // a wrong match on the best-supported plane

  const std::vector<int> largest = drop_off_plane(list, features, rig.marker, rig.camera, 3.0, 6);
  EXPECT_EQ(list[moved].dropped, Dropped::off_plane);
  int most = per_plane[biggest] - 1;  // the survivors of the plane that has the most of them
  for (const auto& [plane, n] : per_plane)
    if (plane != biggest) most = std::max(most, n);
  ASSERT_EQ(static_cast<int>(largest.size()), most);
  for (int i : largest) EXPECT_EQ(list[i].plane, list[largest.front()].plane);
  for (std::size_t i = 0; i < list.size(); ++i)
    if (static_cast<int>(i) != moved) EXPECT_EQ(list[i].dropped, Dropped::kept) << i;
}

}  // namespace
}  // namespace semtwin::mapping
