#include "collision/shape_geometry.hpp"

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/cone.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/math/bv/OBBRSS.h>

#include <algorithm>
#include <cmath>

#include "collision/mesh_loader.hpp"
#include "core/error.hpp"

namespace semtwin {

namespace {

// The convex hull of two parallel regular polygons at z = -h/2 (circumscribing radius r0) and
// z = +h/2 (circumscribing r1), as a closed triangle mesh with outward faces. (As an fcl::Convex it
// would be exact in principle, but FCL 0.7's own GJK misses collisions between such a polytope and
// a box, see the tests; meshes go through its triangle tests, which do not.)
TriangleMesh frustum(double r0, double r1, double h, int sides) {
  TriangleMesh m;
  const double stretch = 1.0 / std::cos(M_PI / sides);  // corners of a polygon whose edges touch the circle
  for (int ring = 0; ring < 2; ++ring)
    for (int k = 0; k < sides; ++k) {
      const double angle = 2 * M_PI * k / sides;
      const double r = (ring == 0 ? r0 : r1) * stretch;
      m.vertices.emplace_back(r * std::cos(angle), r * std::sin(angle), ring == 0 ? -h / 2 : h / 2);
    }
  for (int k = 1; k + 1 < sides; ++k) {
    m.triangles.push_back({0, k + 1, k});                            // bottom, facing -z
    m.triangles.push_back({sides, sides + k, sides + k + 1});        // top, facing +z
  }
  for (int k = 0; k < sides; ++k) {
    const int next = (k + 1) % sides;
    m.triangles.push_back({k, next, sides + next});
    m.triangles.push_back({k, sides + next, sides + k});
  }
  return m;
}

std::shared_ptr<fcl::BVHModel<fcl::OBBRSS<double>>> bvh(const TriangleMesh& mesh) {
  auto model = std::make_shared<fcl::BVHModel<fcl::OBBRSS<double>>>();
  std::vector<fcl::Triangle> triangles;
  triangles.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles) triangles.emplace_back(t[0], t[1], t[2]);
  model->beginModel(static_cast<int>(triangles.size()), static_cast<int>(mesh.vertices.size()));
  model->addSubModel(mesh.vertices, triangles);
  model->endModel();
  return model;
}

}  // namespace

int circumscribing_sides(double radius, double tolerance) {
  if (!(tolerance > 0)) throw InvalidInput("the truncated-cone tolerance must be positive");
  const double cos_half = radius / (radius + tolerance);
  const int n = static_cast<int>(std::ceil(M_PI / std::acos(cos_half)));
  return std::clamp(n, 32, 1024);
}

ShapeGeometry make_shape_geometry(const Shape& shape, double frustum_tolerance_mm) {
  ShapeGeometry g;
  g.body_from_shape = shape.body_from_shape;
  g.type = shape.type;
  switch (shape.type) {
    case ShapeType::Box: {
      g.geometry = std::make_shared<fcl::Box<double>>(shape.size.x(), shape.size.y(), shape.size.z());
      g.local_box = Eigen::AlignedBox3d(-shape.size / 2, shape.size / 2);
      g.bounding_radius = shape.size.norm() / 2;
      g.solid.kind = ConvexSolid::Kind::Box;
      g.solid.half_size = shape.size / 2;
      break;
    }
    case ShapeType::Sphere: {
      g.geometry = std::make_shared<fcl::Sphere<double>>(shape.radius);
      g.sphere_radius = shape.radius;
      g.solid.kind = ConvexSolid::Kind::Sphere;
      g.solid.radius = shape.radius;
      g.local_box = Eigen::AlignedBox3d(Eigen::Vector3d::Constant(-shape.radius), Eigen::Vector3d::Constant(shape.radius));
      g.bounding_radius = shape.radius;
      break;
    }
    case ShapeType::Cylinder:
    case ShapeType::Cone: {
      const double r0 = shape.radius;
      const double r1 = shape.type == ShapeType::Cylinder ? shape.radius : shape.radius_top;
      const double h = shape.height;
      double r_box = std::max(r0, r1);
      g.solid.kind = ConvexSolid::Kind::Frustum;
      g.solid.r0 = r0;
      g.solid.r1 = r1;
      g.solid.half_height = h / 2;
      if (r1 == r0) {
        g.geometry = std::make_shared<fcl::Cylinder<double>>(r0, h);
      } else if (r1 == 0) {
        g.geometry = std::make_shared<fcl::Cone<double>>(r0, h);
      } else {
        g.polygon_sides = circumscribing_sides(r_box, frustum_tolerance_mm);
        const TriangleMesh prism = frustum(r0, r1, h, g.polygon_sides);
        g.vertices = prism.vertices;
        g.geometry = bvh(prism);
        g.bvh = g.frustum = true;
        r_box /= std::cos(M_PI / g.polygon_sides);
      }
      g.local_box = Eigen::AlignedBox3d(Eigen::Vector3d(-r_box, -r_box, -h / 2), Eigen::Vector3d(r_box, r_box, h / 2));
      g.bounding_radius = std::hypot(r_box, h / 2);
      break;
    }
    case ShapeType::Mesh: {
      const TriangleMesh mesh = load_mesh(shape.mesh_file, shape.mesh_scale);
      g.geometry = bvh(mesh);
      g.is_mesh = g.bvh = true;
      g.local_box.setEmpty();
      for (const Eigen::Vector3d& v : mesh.vertices) {
        g.local_box.extend(v);
        g.bounding_radius = std::max(g.bounding_radius, v.norm());
      }
      break;
    }
  }
  g.geometry->computeLocalAABB();
  return g;
}

}  // namespace semtwin
