// The set-up's solids at one configuration as a scene a ray can be cast into: boxes, cylinders,
// cones and spheres, each with its body and material. Meshes are not ray-cast (see skipped()).
#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "setup/setup.hpp"

namespace semtwin::render {

struct RayHit {
  double distance = 0;       // along the ray's unit direction, mm
  Eigen::Vector3d point;     // scene frame
  Eigen::Vector3d normal;    // unit, facing the ray's origin side of the surface
  int body = -1;             // index into Setup::bodies
  int material = -1;         // index into Setup::materials, -1: the neutral default
};

class RayScene {
 public:
  // `scene_from_bodies[i]` places Setup::bodies[i] (e.g. camera_from_body for every body).
  RayScene(const Setup& setup, const std::vector<Eigen::Isometry3d>& scene_from_bodies);

  // The nearest surface the ray meets in (min_distance, max_distance); `direction` is unit.
  std::optional<RayHit> first_hit(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                                  double max_distance, double min_distance = 1e-6) const;
  // Whether anything lies on the segment (shadow rays).
  bool blocked(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double max_distance,
               double min_distance = 1e-6) const;

  // The same scene with only the solids whose bounding sphere (centre, radius, scene frame) `keep`
  // accepts: rays that can only meet those (a pixel box's frustum, a shadow ray's corridor) test
  // nothing else.
  template <typename Keep>
  RayScene restricted(Keep keep) const {
    RayScene out;
    out.skipped_ = skipped_;
    for (const Solid& s : solids_)
      if (keep(s.centre, s.bound_radius)) out.solids_.push_back(s);
    return out;
  }
  // The same scene without the solids further than `reach` from `point` (each solid's box in its
  // own frame: exact for boxes, a bound for the others): what rays that start near `point` and
  // end within `reach` of it can meet. Tighter than a bounding sphere for a long wall.
  RayScene within(const Eigen::Vector3d& point, double reach) const;
  std::size_t size() const { return solids_.size(); }

  bool has_skipped() const { return skipped_ > 0; }
  int skipped() const { return skipped_; }

 private:
  RayScene() = default;
  struct Solid {
    ShapeType type;
    Eigen::Isometry3d shape_from_scene;
    Eigen::Matrix3d scene_from_shape_rotation;
    Eigen::Vector3d half;    // box half extents; cylinder (r, r, h/2); sphere (r, r, r); cone (max r, r_top, h/2)
    double cone_bottom = 0;  // cone: radius at -h/2
    Eigen::Vector3d centre;  // scene frame, for the bounding-sphere test
    double bound_radius;
    int body, material;
  };
  // Distance along the ray to the solid's entry, with the entry normal in the shape frame.
  static bool intersect_cone(const Solid& s, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double min_distance,
                             double max_distance, double& distance, Eigen::Vector3d& normal);
  static bool intersect(const Solid& s, const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                        double min_distance, double max_distance, double& distance, Eigen::Vector3d& normal);
  std::vector<Solid> solids_;
  int skipped_ = 0;
};

}  // namespace semtwin::render
