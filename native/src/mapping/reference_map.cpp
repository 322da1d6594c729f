#include "mapping/reference_map.hpp"

#include <cmath>

#include "core/error.hpp"

namespace semtwin::mapping {

ReferenceMap build_reference_map(const GrayImage& render, const std::vector<std::uint8_t>& marker_mask,
                                 const MarkerModel& marker, const geometry::Camera& camera,
                                 const geometry::Pose& camera_from_marker, const ReferenceMapOptions& options) {
  const int w = render.width(), h = render.height();
  if (!marker_mask.empty() && marker_mask.size() != static_cast<std::size_t>(w) * h)
    throw InvalidInput("reference map: the marker mask is " + std::to_string(marker_mask.size()) +
                       " pixels, the render " + std::to_string(w) + "x" + std::to_string(h));
  SurfOptions surf = options.surf;
  surf.mask = marker_mask.empty() ? nullptr : marker_mask.data();
  const SurfFeatures all = detect_and_describe(render, surf);

  ReferenceMap map;
  map.camera_from_marker = camera_from_marker;
  map.image = render;
  map.surface = sample_marker_surface(render, marker_mask, marker, camera, camera_from_marker, options.surface);
  map.detected = static_cast<int>(all.features.size());
  std::vector<int> kept;
  const double m = options.face_margin_px;
  for (std::size_t i = 0; i < all.features.size(); ++i) {
    const Feature& f = all.features[i];
    const Eigen::Vector2d px(f.x, f.y);
    const auto hit = marker.raycast(camera, camera_from_marker, px);
    if (!hit) continue;
    bool one_face = true;
    for (const Eigen::Vector2d& d : {Eigen::Vector2d(m, 0), Eigen::Vector2d(-m, 0), Eigen::Vector2d(0, m),
                                    Eigen::Vector2d(0, -m)}) {
      const auto around = marker.raycast(camera, camera_from_marker, px + d);
      one_face = one_face && around && around->plane == hit->plane;
      const int ux = static_cast<int>(std::lround(f.x + d.x())), uy = static_cast<int>(std::lround(f.y + d.y()));
      if (!marker_mask.empty())
        one_face = one_face && ux >= 0 && uy >= 0 && ux < w && uy < h && marker_mask[std::size_t(uy) * w + ux];
    }
    if (!one_face) continue;
    kept.push_back(static_cast<int>(i));
    map.points.push_back({hit->point, hit->plane});
  }
  map.features.descriptors.resize(static_cast<Eigen::Index>(kept.size()), all.descriptors.cols());
  for (std::size_t k = 0; k < kept.size(); ++k) {
    map.features.features.push_back(all.features[kept[k]]);
    map.features.descriptors.row(static_cast<Eigen::Index>(k)) = all.descriptors.row(kept[k]);
  }
  return map;
}

}  // namespace semtwin::mapping
