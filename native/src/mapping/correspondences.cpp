#include "mapping/correspondences.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include <opencv2/imgproc.hpp>

#include "geometry/robust_homography.hpp"

namespace semtwin::mapping {

namespace {

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

}  // namespace

const char* to_string(Dropped dropped) {
  switch (dropped) {
    case Dropped::kept: return "inlier";
    case Dropped::static_point: return "static";
    case Dropped::outside_marker: return "outside marker";
    case Dropped::off_plane: return "off plane H";
    case Dropped::reprojection: return "reprojection";
  }
  return "?";
}

Correspondences merge_matches(const SurfFeatures& frame, const ReferenceMap& map, const std::vector<Match>& to_map,
                              const TrackedFeatures& previous, const std::vector<Match>& to_previous) {
  Correspondences c;
  c.moved_px.assign(frame.features.size(), std::numeric_limits<double>::quiet_NaN());
  std::vector<int> paired(frame.features.size(), 0);
  for (const Match& m : to_map) {
    paired[m.query] = 1;
    c.list.push_back({m.query, map.points[m.train].marker_xyz, map.points[m.train].plane, CorrespondenceSource::map});
  }
  for (const Match& m : to_previous) {
    const Feature& a = frame.features[m.query];
    const Feature& b = previous.features.features[m.train];
    c.moved_px[m.query] = std::hypot(a.x - b.x, a.y - b.y);
    if (paired[m.query]) continue;  // the map's 3D position is exact: keep it
    const Eigen::Vector3d& xyz = previous.points[m.train].marker_xyz;
    if (std::any_of(c.list.begin(), c.list.end(), [&](const Correspondence& k) { return k.marker_xyz == xyz; }))
      continue;
    paired[m.query] = 1;
    c.list.push_back({m.query, xyz, previous.points[m.train].plane, CorrespondenceSource::previous_frame});
  }
  return c;
}

void drop_static_points(Correspondences& c, double static_px, double moving_px) {
  std::vector<double> displacements;
  for (const Correspondence& k : c.list)
    if (!std::isnan(c.moved_px[k.feature])) displacements.push_back(c.moved_px[k.feature]);
  if (median(displacements) <= moving_px) return;  // the marker stands still: nothing tells them apart
  for (Correspondence& k : c.list)
    if (!std::isnan(c.moved_px[k.feature]) && c.moved_px[k.feature] < static_px) k.dropped = Dropped::static_point;
}

void drop_outside_outline(std::vector<Correspondence>& list, const std::vector<Feature>& features,
                          const std::vector<Eigen::Vector2d>& outline, double margin_px) {
  if (outline.empty()) return;
  std::vector<cv::Point2f> polygon;
  for (const Eigen::Vector2d& p : outline) polygon.emplace_back(float(p.x()), float(p.y()));
  for (Correspondence& k : list) {
    const Feature& f = features[k.feature];
    if (k.dropped == Dropped::kept &&
        cv::pointPolygonTest(polygon, cv::Point2f(float(f.x), float(f.y)), true) < -margin_px)
      k.dropped = Dropped::outside_marker;
  }
}

std::vector<int> drop_off_plane(std::vector<Correspondence>& list, const std::vector<Feature>& features,
                                const MarkerModel& marker, const geometry::Camera& camera, double threshold_px,
                                int min_plane_points) {
  std::map<int, std::vector<int>> by_plane;
  for (std::size_t i = 0; i < list.size(); ++i)
    if (list[i].dropped == Dropped::kept) by_plane[list[i].plane].push_back(static_cast<int>(i));
  geometry::RobustHomographyOptions options;
  options.threshold_px = threshold_px;
  std::vector<int> largest;
  for (const auto& [plane, members] : by_plane) {
    if (static_cast<int>(members.size()) < min_plane_points) continue;
    Eigen::Matrix2Xd src(2, members.size()), dst(2, members.size());
    for (std::size_t k = 0; k < members.size(); ++k) {
      const Correspondence& c = list[members[k]];
      src.col(k) = marker.in_plane(plane, c.marker_xyz);
      dst.col(k) = camera.ideal_pixel({features[c.feature].x, features[c.feature].y});
    }
    const geometry::RobustHomography h = geometry::find_homography(src, dst, options);
    std::vector<int> survivors;
    for (std::size_t k = 0; k < members.size(); ++k) {
      if (h.found && h.inliers[k]) survivors.push_back(members[k]);
      else list[members[k]].dropped = Dropped::off_plane;
    }
    if (survivors.size() > largest.size()) largest = std::move(survivors);
  }
  return largest;
}

std::vector<int> kept(const std::vector<Correspondence>& list) {
  std::vector<int> out;
  for (std::size_t i = 0; i < list.size(); ++i)
    if (list[i].dropped == Dropped::kept) out.push_back(static_cast<int>(i));
  return out;
}

}  // namespace semtwin::mapping
