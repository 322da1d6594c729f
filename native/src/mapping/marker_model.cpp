#include "mapping/marker_model.hpp"

#include <cmath>
#include <limits>

#include "core/error.hpp"

namespace semtwin::mapping {

MarkerModel MarkerModel::from_setup(const Setup& setup) {
  const Body* body = setup.find_body(setup.marker.body);
  const Frame* frame = setup.find_frame("marker");
  if (!body || !frame) throw InvalidInput("the set-up has no marker body or frame");
  const Eigen::Isometry3d marker_from_body = frame->body_from_frame.inverse();
  std::vector<MarkerBox> boxes;
  for (const Shape& s : body->shapes) {
    const Eigen::Isometry3d marker_from_shape = marker_from_body * s.body_from_shape;
    const Eigen::Matrix3d r = marker_from_shape.linear();
    if (s.type != ShapeType::Box || (r.cwiseAbs() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-9)
      throw InvalidInput("mapping needs the marker made of boxes aligned with the marker's axes");
    const Eigen::Vector3d half = (r.cwiseAbs() * s.size) / 2;
    boxes.push_back({marker_from_shape.translation() - half, marker_from_shape.translation() + half});
  }
  return MarkerModel(std::move(boxes));
}

MarkerModel::MarkerModel(std::vector<MarkerBox> boxes) : boxes_(std::move(boxes)) {
  for (const MarkerBox& b : boxes_) {
    std::array<int, 6> faces{};
    for (int axis = 0; axis < 3; ++axis) {
      faces[2 * axis] = plane_of(axis, b.lower[axis], -1);
      faces[2 * axis + 1] = plane_of(axis, b.upper[axis], +1);
    }
    face_plane_.push_back(faces);
  }
}

int MarkerModel::plane_of(int axis, double offset, int sign) {
  for (std::size_t i = 0; i < planes_.size(); ++i)
    if (planes_[i].axis == axis && planes_[i].sign == sign && std::abs(planes_[i].offset - offset) < 1e-9)
      return static_cast<int>(i);
  planes_.push_back({axis, offset, sign});
  return static_cast<int>(planes_.size()) - 1;
}

Eigen::Vector2d MarkerModel::in_plane(int plane, const Eigen::Vector3d& p) const {
  switch (planes_[plane].axis) {
    case 0: return {p.y(), p.z()};
    case 1: return {p.x(), p.z()};
    default: return {p.x(), p.y()};
  }
}

std::optional<MarkerHit> MarkerModel::raycast(const geometry::Camera& camera, const geometry::Pose& camera_from_marker,
                                              const Eigen::Vector2d& pixel) const {
  const Eigen::Vector2d n = camera.normalised(camera.ideal_pixel(pixel));
  const geometry::Pose marker_from_camera = camera_from_marker.inverse();
  const Eigen::Vector3d origin = marker_from_camera.t;
  const Eigen::Vector3d dir = marker_from_camera.R * Eigen::Vector3d(n.x(), n.y(), 1.0);
  double best = std::numeric_limits<double>::infinity();
  std::optional<MarkerHit> hit;
  for (std::size_t b = 0; b < boxes_.size(); ++b) {
    // Slab method: the entry face is the axis whose slab the ray enters last.
    double t_enter = -std::numeric_limits<double>::infinity(), t_exit = std::numeric_limits<double>::infinity();
    int enter_face = -1;
    for (int axis = 0; axis < 3; ++axis) {
      if (std::abs(dir[axis]) < 1e-15) {
        if (origin[axis] < boxes_[b].lower[axis] || origin[axis] > boxes_[b].upper[axis]) t_exit = -1;
        continue;
      }
      double t0 = (boxes_[b].lower[axis] - origin[axis]) / dir[axis];
      double t1 = (boxes_[b].upper[axis] - origin[axis]) / dir[axis];
      int face0 = 2 * axis, face1 = 2 * axis + 1;
      if (t0 > t1) {
        std::swap(t0, t1);
        std::swap(face0, face1);
      }
      if (t0 > t_enter) {
        t_enter = t0;
        enter_face = face0;
      }
      t_exit = std::min(t_exit, t1);
    }
    if (enter_face < 0 || t_enter > t_exit || t_enter <= 0 || t_enter >= best) continue;
    best = t_enter;
    hit = MarkerHit{origin + t_enter * dir, face_plane_[b][enter_face]};
  }
  return hit;
}

std::vector<Eigen::Vector3d> MarkerModel::corners() const {
  std::vector<Eigen::Vector3d> out;
  for (const MarkerBox& b : boxes_)
    for (int i = 0; i < 8; ++i)
      out.emplace_back(i & 1 ? b.upper.x() : b.lower.x(), i & 2 ? b.upper.y() : b.lower.y(),
                       i & 4 ? b.upper.z() : b.lower.z());
  return out;
}

std::vector<Eigen::Vector3d> MarkerModel::visible_corners(const geometry::Camera& camera,
                                                          const geometry::Pose& camera_from_marker) const {
  std::vector<Eigen::Vector3d> out;
  for (const Eigen::Vector3d& corner : corners()) {
    bool seen_before = false;
    for (const Eigen::Vector3d& o : out) seen_before = seen_before || (o - corner).norm() < 1e-9;
    if (seen_before) continue;
    const Eigen::Vector3d c = camera_from_marker * corner;
    if (c.z() <= 0) continue;
    const Eigen::Vector2d px = camera.pixel(Eigen::Vector2d(c.x() / c.z(), c.y() / c.z()));
    const auto hit = raycast(camera, camera_from_marker, px);
    // The ray to the corner must first meet the marker at the corner itself.
    if (hit && (hit->point - corner).norm() < 1e-6) out.push_back(corner);
  }
  return out;
}

}  // namespace semtwin::mapping
