#include "setup/setup.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "core/error.hpp"
#include "setup/json_reader.hpp"

namespace semtwin {

using json_reader::Node;

namespace {

constexpr double kDegToRad = M_PI / 180.0;
// Ceilings that keep a corrupt or hostile file from exhausting memory or time; a real set-up (the
// reference is 16 KB) is far below each.
constexpr std::size_t kMaxDocumentBytes = 4u << 20;
constexpr long long kMaxCameraPixels = 1LL << 25;  // as read_gray_image's
constexpr int kMaxMarkerGrid = 100;

// Name lookups in sets: the validation stays quick on a document holding thousands of items.
template <typename T>
std::set<std::string> names_of(const std::vector<T>& items) {
  std::set<std::string> names;
  for (const T& item : items) names.insert(item.name);
  return names;
}

// A look-at origin: eye and target in the parent's frame and an up direction. The frame's z points
// from eye to target and its y against up: OpenCV's camera axes (x right, y down, z forward).
Eigen::Isometry3d read_look_at(const Node& n) {
  n.only({"eye", "target", "up"});
  const Eigen::Vector3d eye = n.at("eye").vec3();
  const Eigen::Vector3d target = n.at("target").vec3();
  const Eigen::Vector3d up = n.has("up") ? n.at("up").vec3() : Eigen::Vector3d(0, 0, 1);
  if ((target - eye).norm() < 1e-9) n.fail("eye and target coincide");
  const Eigen::Vector3d z = (target - eye).normalized();
  const Eigen::Vector3d right = z.cross(up);
  if (up.norm() == 0 || right.norm() < 1e-9 * up.norm()) n.fail("up is parallel to the view direction");
  const Eigen::Vector3d x = right.normalized();
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() << x, z.cross(x), z;
  t.translation() = eye;
  return t;
}

// An origin is {"xyz": [mm], "rpy": [deg]} (both optional) or a look-at {"eye", "target", "up"}.
Eigen::Isometry3d read_origin(const Node& n) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  if (n.has("eye")) {
    t = read_look_at(n);
  } else {
    n.only({"xyz", "rpy"});
    if (n.has("rpy")) t.linear() = rotation_from_rpy_deg(n.at("rpy").vec3());
    if (n.has("xyz")) t.translation() = n.at("xyz").vec3();
  }
  // Finite numbers can still overflow on the way (a look-at 1e308 mm away): refuse the pose.
  if (!t.matrix().allFinite()) n.fail("the pose is not finite (its coordinates are too large)");
  return t;
}

Eigen::Isometry3d origin_or_identity(const Node& parent, const char* key) {
  return parent.has(key) ? read_origin(parent.at(key)) : Eigen::Isometry3d::Identity();
}

Eigen::Vector3d read_color(const Node& n) {
  Eigen::Vector3d c = n.vec3();
  if ((c.array() < 0).any() || (c.array() > 1).any()) n.fail("colour components must lie in [0, 1]");
  return c;
}

Material read_material(const std::string& name, const Node& n) {
  n.only({"color", "roughness", "metallic", "emission"});
  Material m;
  m.name = name;
  if (n.has("color")) m.color = read_color(n.at("color"));
  m.roughness = n.number_or("roughness", m.roughness);
  m.metallic = n.number_or("metallic", m.metallic);
  m.emission = n.number_or("emission", m.emission);
  if (m.roughness < 0 || m.roughness > 1) n.at("roughness").fail("must lie in [0, 1]");
  if (m.metallic < 0 || m.metallic > 1) n.at("metallic").fail("must lie in [0, 1]");
  if (m.emission < 0) n.at("emission").fail("must not be negative");
  return m;
}

Shape read_shape(const Node& n, const std::string& base_dir) {
  n.only({"type", "size", "radius", "radius_top", "height", "file", "scale", "origin", "material"});
  Shape s;
  const std::string type = n.at("type").string();
  if (type == "box") {
    s.type = ShapeType::Box;
    s.size = n.at("size").vec3();
    if ((s.size.array() <= 0).any()) n.at("size").fail("box extents must be positive");
  } else if (type == "cylinder") {
    s.type = ShapeType::Cylinder;
    s.radius = n.at("radius").positive();
    s.height = n.at("height").positive();
  } else if (type == "cone") {
    s.type = ShapeType::Cone;
    s.radius = n.at("radius").positive();
    s.radius_top = n.number_or("radius_top", 0.0);
    if (s.radius_top < 0) n.at("radius_top").fail("must not be negative");
    s.height = n.at("height").positive();
  } else if (type == "sphere") {
    s.type = ShapeType::Sphere;
    s.radius = n.at("radius").positive();
  } else if (type == "mesh") {
    s.type = ShapeType::Mesh;
    const Node file = n.at("file");
    std::filesystem::path p(file.string());
    if (p.is_relative()) p = std::filesystem::path(base_dir) / p;
    const std::string ext = p.extension().string();
    if (ext != ".stl" && ext != ".obj" && ext != ".ply")
      file.fail("mesh files must be .stl, .obj or .ply, got '" + ext + "'");
    std::error_code ec;  // the non-throwing form: a name too long for the system is "not found" too
    if (!std::filesystem::is_regular_file(p, ec)) file.fail("mesh file not found: " + p.string());
    s.mesh_file = std::filesystem::absolute(p).lexically_normal().string();
    s.mesh_scale = n.positive_or("scale", 1.0);
  } else {
    n.at("type").fail("unknown shape type '" + type + "' (expected box, cylinder, cone, sphere or mesh)");
  }
  s.body_from_shape = origin_or_identity(n, "origin");
  s.material = n.string_or("material", "");
  return s;
}

Joint read_joint(const Node& n) {
  n.only({"name", "type", "parent", "child", "origin", "axis", "limits", "step", "home", "wraps"});
  Joint j;
  j.name = n.at("name").name();
  if (j.name.find('.') == std::string::npos || j.name.front() == '.' || j.name.back() == '.')
    n.at("name").fail("joint names are 'body.joint', e.g. 'stage.x'; got '" + j.name + "'");
  const std::string type = n.at("type").string();
  if (type == "fixed") j.type = JointType::Fixed;
  else if (type == "prismatic") j.type = JointType::Prismatic;
  else if (type == "revolute") j.type = JointType::Revolute;
  else n.at("type").fail("unknown joint type '" + type + "' (expected fixed, prismatic or revolute)");
  j.parent = n.at("parent").name();
  j.child = n.at("child").name();
  j.parent_from_joint = origin_or_identity(n, "origin");
  if (!j.movable()) {
    for (const char* key : {"axis", "limits", "step", "home", "wraps"})
      if (n.has(key)) n.at(key).fail("a fixed joint has no " + std::string(key));
    return j;
  }
  const Node axis = n.at("axis");
  j.axis = axis.vec3();
  if (j.axis.norm() < 1e-12) axis.fail("axis must not be zero");
  j.axis.stableNormalize();  // scaled first: an axis of 1e308 mm would overflow the plain norm
  if (!j.axis.allFinite()) axis.fail("axis is not a finite direction");
  const Node limits = n.at("limits");
  const Eigen::Vector2d lim = limits.vec2();
  j.lower = lim.x();
  j.upper = lim.y();
  if (!(j.lower < j.upper)) limits.fail("lower limit must be below the upper limit");
  if (!std::isfinite(j.upper - j.lower)) limits.fail("the range between the limits is not finite");
  j.step = n.at("step").positive();
  if (j.step > j.upper - j.lower) n.at("step").fail("step is larger than the joint's range");
  j.home = n.number_or("home", j.lower);
  if (j.home < j.lower || j.home > j.upper)
    n.at("home").fail("home value " + std::to_string(j.home) + " lies outside the limits");
  j.wraps = n.boolean_or("wraps", false);
  if (j.wraps && (j.type != JointType::Revolute || std::abs(j.upper - j.lower - 360.0) > 1e-9))
    n.at("wraps").fail("only a revolute joint with a range of exactly 360 degrees can wrap");
  return j;
}

Camera read_camera(const Node& n) {
  n.only({"name", "body", "pose", "resolution", "focal_length_mm", "pixel_pitch_mm",
          "principal_point_px", "distortion", "frame_rate_hz", "clip_mm", "response", "calibration"});
  // The record of how the camera block was measured (semtwin calibrate: date, images, residuals):
  // for people and tools, the numbers themselves are the fields above.
  if (n.has("calibration")) {
    const Node record = n.at("calibration");
    if (!record.raw().is_object()) record.fail("expected an object (the calibration's record)");
    record.only({"intrinsics", "extrinsics", "response"});
  }
  Camera c;
  c.name = n.has("name") ? n.at("name").name() : "ir_camera";
  c.body = n.has("body") ? n.at("body").name() : "chamber";
  c.body_from_camera = origin_or_identity(n, "pose");
  const Node res = n.at("resolution");
  if (res.size() != 2) res.fail("expected [width, height]");
  c.width = res.at(std::size_t{0}).positive_int();
  c.height = res.at(1).positive_int();
  // The renderer and the mapper hold whole frames: the same ceiling as an image file's.
  if (static_cast<long long>(c.width) * c.height > kMaxCameraPixels)
    res.fail(std::to_string(c.width) + "x" + std::to_string(c.height) + " is more than " +
             std::to_string(kMaxCameraPixels >> 20) + " megapixels");
  c.focal_length_mm = n.at("focal_length_mm").positive();
  const Node pitch = n.at("pixel_pitch_mm");
  if (pitch.raw().is_number()) {
    c.pixel_pitch_mm.setConstant(pitch.positive());
  } else {
    c.pixel_pitch_mm = pitch.vec2();
    if ((c.pixel_pitch_mm.array() <= 0).any()) pitch.fail("pixel pitch must be positive");
  }
  c.principal_point_px = {(c.width - 1) / 2.0, (c.height - 1) / 2.0};
  if (n.has("principal_point_px")) c.principal_point_px = n.at("principal_point_px").vec2();
  if (n.has("distortion")) {
    const Node d = n.at("distortion");
    if (d.size() != 5) d.fail("expected [k1, k2, p1, p2, k3]");
    for (std::size_t i = 0; i < 5; ++i) c.distortion[i] = d.at(i).number();
  }
  if (!c.K().allFinite()) n.at("focal_length_mm").fail("focal length over pixel pitch is not finite");
  c.frame_rate_hz = n.at("frame_rate_hz").positive();
  if (n.has("response")) {
    const Node r = n.at("response");
    if (r.raw().is_string()) {
      const std::string kind = r.string();
      if (kind == "linear") c.response = ToneResponse::linear_response();
      else if (kind == "srgb") c.response = ToneResponse::srgb();
      else r.fail("expected \"linear\", \"srgb\" or {\"gamma\": g}, got \"" + kind + "\"");
    } else {
      r.only({"gamma"});
      const double g = r.at("gamma").positive();
      if (g > 4) r.at("gamma").fail("expected a gamma in (0, 4]");
      c.response = ToneResponse::power(g);
    }
  }
  if (n.has("clip_mm")) {
    const Eigen::Vector2d clip = n.at("clip_mm").vec2();
    if (!(clip.x() > 0 && clip.y() > clip.x())) n.at("clip_mm").fail("expected 0 < near < far");
    c.clip_start_mm = clip.x();
    c.clip_end_mm = clip.y();
  }
  return c;
}

Marker read_marker(const Node& n) {
  n.only({"body", "plate", "cubes", "materials"});
  Marker m;
  m.body = n.at("body").name();
  m.plate = n.at("plate").vec3();
  if ((m.plate.array() <= 0).any()) n.at("plate").fail("plate extents must be positive");
  const Node cubes = n.at("cubes");
  cubes.only({"rows", "cols", "size", "gap"});
  m.rows = cubes.at("rows").positive_int();
  m.cols = cubes.at("cols").positive_int();
  // Every cube becomes a shape (and a box to render): a ceiling far above any real marker.
  if (m.rows > kMaxMarkerGrid) cubes.at("rows").fail("more than " + std::to_string(kMaxMarkerGrid) + " rows");
  if (m.cols > kMaxMarkerGrid) cubes.at("cols").fail("more than " + std::to_string(kMaxMarkerGrid) + " columns");
  m.cube_size = cubes.at("size").positive();
  m.cube_gap = cubes.number_or("gap", 0.0);
  if (m.cube_gap < 0) cubes.at("gap").fail("must not be negative");
  const double span_x = m.cols * m.cube_size + (m.cols - 1) * m.cube_gap;
  const double span_y = m.rows * m.cube_size + (m.rows - 1) * m.cube_gap;
  if (span_x > m.plate.x() || span_y > m.plate.y()) cubes.fail("the cube grid does not fit on the plate");
  if (n.has("materials")) {
    const Node mats = n.at("materials");
    mats.only({"plate", "cubes"});
    m.plate_material = mats.string_or("plate", "");
    m.cube_material = mats.string_or("cubes", "");
  }
  return m;
}

Light read_light(const Node& n) {
  n.only({"name", "type", "body", "origin", "power_w", "size_mm", "color"});
  Light l;
  l.name = n.at("name").name();
  const std::string type = n.at("type").string();
  if (type == "point") l.type = LightType::Point;
  else if (type == "area") l.type = LightType::Area;
  else if (type == "spot") l.type = LightType::Spot;
  else n.at("type").fail("unknown light type '" + type + "' (expected point, area or spot)");
  l.body = n.has("body") ? n.at("body").name() : "chamber";
  l.body_from_light = origin_or_identity(n, "origin");
  l.power_w = n.at("power_w").positive();
  l.size_mm = n.positive_or("size_mm", 1.0);
  if (n.has("color")) l.color = read_color(n.at("color"));
  return l;
}

// collision: {"warning_distance_mm": 0.5,
//             "allow": [{"bodies": [a, b], "reason": "..."}],
//             "warnings": [{"bodies": [a, b], "distance_mm": 0.5}]}
CollisionSettings read_collision(const Node& n, const Setup& s) {
  n.only({"warning_distance_mm", "allow", "warnings"});
  CollisionSettings c;
  c.warning_distance_mm = n.number_or("warning_distance_mm", c.warning_distance_mm);
  if (c.warning_distance_mm < 0) n.at("warning_distance_mm").fail("must not be negative");
  const std::set<std::string> body_names = names_of(s.bodies);
  auto read_pair = [&](const Node& item) {
    const Node bodies = item.at("bodies");
    if (bodies.size() != 2) bodies.fail("expected two body names");
    BodyPair p;
    p.a = bodies.at(std::size_t{0}).name();
    p.b = bodies.at(1).name();
    if (!body_names.count(p.a)) bodies.at(std::size_t{0}).fail("no body named '" + p.a + "'");
    if (!body_names.count(p.b)) bodies.at(1).fail("no body named '" + p.b + "'");
    if (p.a == p.b) bodies.fail("a body is not paired with itself");
    return p;
  };
  if (n.has("allow")) {
    const Node allow = n.at("allow");
    for (std::size_t i = 0; i < allow.size(); ++i) {
      allow.at(i).only({"bodies", "reason"});
      BodyPair p = read_pair(allow.at(i));
      p.reason = allow.at(i).string_or("reason", "");
      c.allowed.push_back(p);
    }
  }
  if (n.has("warnings")) {
    const Node warnings = n.at("warnings");
    for (std::size_t i = 0; i < warnings.size(); ++i) {
      warnings.at(i).only({"bodies", "distance_mm"});
      BodyPair p = read_pair(warnings.at(i));
      p.distance_mm = warnings.at(i).at("distance_mm").number();
      if (p.distance_mm < 0) warnings.at(i).at("distance_mm").fail("must not be negative");
      c.warnings.push_back(p);
    }
  }
  return c;
}

// actuators: [{"joint": "stage.x", "drive": "stepper" | "stick_slip", "steps_per_s": 4000,
//               "max_steps_per_command": 2000, "channel": "X", "travel_error": 0.01,
//               "reversal_error_steps": 20, "drift_per_s": 0.00025}]
std::vector<Actuator> read_actuators(const Node& n, const Setup& s) {
  std::vector<Actuator> out;
  for (std::size_t i = 0; i < n.size(); ++i) {
    const Node a = n.at(i);
    a.only({"joint", "drive", "steps_per_s", "max_steps_per_command", "channel", "travel_error",
            "reversal_error_steps", "drift_per_s"});
    Actuator act;
    act.joint = a.at("joint").name();
    const Joint* j = s.find_joint(act.joint);
    if (!j) a.at("joint").fail("no joint named '" + act.joint + "'");
    if (!j->movable()) a.at("joint").fail("joint '" + act.joint + "' is fixed: nothing to actuate");
    for (const Actuator& other : out)
      if (other.joint == act.joint) a.at("joint").fail("joint '" + act.joint + "' is actuated twice");
    const std::string drive = a.at("drive").string();
    if (drive == "stepper") act.drive = DriveType::Stepper;
    else if (drive == "stick_slip") act.drive = DriveType::StickSlip;
    else a.at("drive").fail("unknown drive '" + drive + "' (expected stepper or stick_slip)");
    act.steps_per_s = a.positive_or("steps_per_s", act.steps_per_s);
    if (a.has("max_steps_per_command")) act.max_steps_per_command = a.at("max_steps_per_command").positive_int();
    act.channel = a.has("channel") ? a.at("channel").name() : act.joint;
    act.travel_error = a.number_or("travel_error", act.drive == DriveType::StickSlip ? 0.3 : 0.01);
    if (!(act.travel_error >= 0 && act.travel_error < 1)) a.at("travel_error").fail("must be a fraction in [0, 1)");
    act.reversal_error_steps = a.number_or("reversal_error_steps", 0.0);
    if (!(act.reversal_error_steps >= 0 && act.reversal_error_steps < 1e6))
      a.at("reversal_error_steps").fail("must be a number of steps, 0 or more");
    act.drift_per_s = a.number_or("drift_per_s", 0.0);
    if (!(act.drift_per_s >= 0 && act.drift_per_s < 1e6)) a.at("drift_per_s").fail("must be a rate, 0 or more");
    out.push_back(act);
  }
  return out;
}

// The marker's plate and cubes become ordinary shapes of its body, so that every consumer (the
// rig builder, collision) sees one kind of geometry.
void add_marker_shapes(const Marker& m, Body& body) {
  Shape plate;
  plate.type = ShapeType::Box;
  plate.size = m.plate;
  plate.body_from_shape.translation() = Eigen::Vector3d(0, 0, -m.plate.z() / 2);
  plate.material = m.plate_material;
  body.shapes.push_back(plate);
  for (const Eigen::Vector3d& top : m.cube_top_centres()) {
    Shape cube;
    cube.type = ShapeType::Box;
    cube.size.setConstant(m.cube_size);
    cube.body_from_shape.translation() = top - Eigen::Vector3d(0, 0, m.cube_size / 2);
    cube.material = m.cube_material;
    body.shapes.push_back(cube);
  }
}

template <typename T>
void require_unique(const std::vector<T>& items, const Node& list, const char* what) {
  std::set<std::string> seen;
  for (std::size_t i = 0; i < items.size(); ++i)
    if (!seen.insert(items[i].name).second)
      list.at(i).at("name").fail(std::string("duplicate ") + what + " name '" + items[i].name + "'");
}

// Every body but the root hangs on exactly one joint, every joint's bodies exist, and walking up
// from any body reaches the chamber. Joints come out ordered parents first, as FK needs them.
void validate_tree(Setup& s, const Node& root) {
  const Node joints = root.at("joints");
  const std::set<std::string> body_names = names_of(s.bodies);
  std::map<std::string, std::size_t> joint_of_child;
  for (std::size_t i = 0; i < s.joints.size(); ++i) {
    const Joint& j = s.joints[i];
    if (!body_names.count(j.parent)) joints.at(i).at("parent").fail("no body named '" + j.parent + "'");
    if (!body_names.count(j.child)) joints.at(i).at("child").fail("no body named '" + j.child + "'");
    if (j.child == "chamber") joints.at(i).at("child").fail("the chamber is the root and cannot move");
    if (!joint_of_child.emplace(j.child, i).second)
      joints.at(i).at("child").fail("body '" + j.child + "' already hangs on joint '" +
                                    s.joints[joint_of_child[j.child]].name + "'");
  }
  const Node bodies = root.at("bodies");
  for (std::size_t i = 1; i < s.bodies.size(); ++i)
    if (!joint_of_child.count(s.bodies[i].name))
      bodies.at(i).fail("body '" + s.bodies[i].name + "' is not carried by any joint");

  // Each joint in file order, its unplaced ancestors first: a file already ordered parents first
  // keeps its order, and the walk is linear in the joints (a long chain written backwards too).
  std::vector<Joint> ordered;
  std::vector<char> state(s.joints.size(), 0);  // 0 unplaced, 1 on the current walk, 2 placed
  for (std::size_t first = 0; first < s.joints.size(); ++first) {
    std::vector<std::size_t> walk;
    for (std::size_t i = first; state[i] == 0;) {
      state[i] = 1;
      walk.push_back(i);
      const auto parent = joint_of_child.find(s.joints[i].parent);
      if (parent == joint_of_child.end()) break;  // the chamber
      if (state[parent->second] == 1)
        joints.at(i).fail("the joints form a loop that never reaches the chamber (through joint '" +
                          s.joints[i].name + "')");
      i = parent->second;
    }
    for (auto it = walk.rbegin(); it != walk.rend(); ++it) {
      state[*it] = 2;
      ordered.push_back(s.joints[*it]);
    }
  }
  s.joints = std::move(ordered);
}

void validate_references(const Setup& s, const Node& root) {
  const std::set<std::string> materials = names_of(s.materials), bodies_named = names_of(s.bodies);
  auto has_body = [&](const std::string& name) { return bodies_named.count(name) > 0; };
  auto check_material = [&](const std::string& name, const Node& where) {
    if (!name.empty() && !materials.count(name)) where.fail("no material named '" + name + "'");
  };
  const Node bodies = root.at("bodies");
  for (std::size_t i = 0; i < s.bodies.size(); ++i) {
    if (!bodies.at(i).has("shapes")) continue;
    const Node shapes = bodies.at(i).at("shapes");
    for (std::size_t k = 0; k < shapes.size(); ++k)
      check_material(s.bodies[i].shapes[k].material, shapes.at(k));
  }
  const Node marker = root.at("marker");
  if (!has_body(s.marker.body)) marker.at("body").fail("no body named '" + s.marker.body + "'");
  check_material(s.marker.plate_material, marker);
  check_material(s.marker.cube_material, marker);
  if (!has_body(s.camera.body)) root.at("camera").fail("no body named '" + s.camera.body + "'");
  if (root.has("frames")) {
    const Node frames = root.at("frames");
    for (std::size_t i = 0; i < s.frames.size(); ++i)
      if (!has_body(s.frames[i].body))
        frames.at(i).at("body").fail("no body named '" + s.frames[i].body + "'");
  }
  if (root.has("lights")) {
    const Node lights = root.at("lights");
    for (std::size_t i = 0; i < s.lights.size(); ++i)
      if (!has_body(s.lights[i].body))
        lights.at(i).at("body").fail("no body named '" + s.lights[i].body + "'");
  }
}

}  // namespace

Eigen::Matrix3d rotation_from_rpy_deg(const Eigen::Vector3d& rpy_deg) {
  const Eigen::Vector3d r = rpy_deg * kDegToRad;
  return (Eigen::AngleAxisd(r.z(), Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(r.y(), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(r.x(), Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Eigen::Matrix3d Camera::K() const {
  Eigen::Matrix3d k = Eigen::Matrix3d::Identity();
  k(0, 0) = focal_length_mm / pixel_pitch_mm.x();
  k(1, 1) = focal_length_mm / pixel_pitch_mm.y();
  k(0, 2) = principal_point_px.x();
  k(1, 2) = principal_point_px.y();
  return k;
}

std::vector<Eigen::Vector3d> Marker::cube_top_centres() const {
  std::vector<Eigen::Vector3d> centres;
  const double pitch = cube_size + cube_gap;
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c)
      centres.emplace_back((c - (cols - 1) / 2.0) * pitch, (r - (rows - 1) / 2.0) * pitch, cube_size);
  return centres;
}

std::array<Eigen::Vector3d, 4> Marker::plate_corners() const {
  const double hx = plate.x() / 2, hy = plate.y() / 2;
  return {Eigen::Vector3d(-hx, -hy, 0), Eigen::Vector3d(hx, -hy, 0), Eigen::Vector3d(hx, hy, 0),
          Eigen::Vector3d(-hx, hy, 0)};
}

template <typename T>
static const T* find_named(const std::vector<T>& items, const std::string& name) {
  for (const T& item : items)
    if (item.name == name) return &item;
  return nullptr;
}
const Body* Setup::find_body(const std::string& n) const { return find_named(bodies, n); }
const Joint* Setup::find_joint(const std::string& n) const { return find_named(joints, n); }
const Material* Setup::find_material(const std::string& n) const { return find_named(materials, n); }
const Frame* Setup::find_frame(const std::string& n) const { return find_named(frames, n); }

Setup parse_setup(const std::string& json_text, const std::string& base_dir,
                  const std::string& source_name) {
  if (json_text.size() > kMaxDocumentBytes)
    throw InvalidInput(source_name + ": " + std::to_string(json_text.size()) + " bytes is more than the " +
                       std::to_string(kMaxDocumentBytes >> 20) + " MiB a set-up description may have");
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(json_text);
  } catch (const nlohmann::json::exception& e) {
    // parse_error, and out_of_range for a number beyond double's range ("1e999").
    throw InvalidInput(source_name + ": not valid JSON: " + e.what());
  }
  const Node root(doc, "", source_name);
  root.only({"name", "units", "materials", "bodies", "joints", "frames", "camera", "marker",
             "lights", "collision", "actuators", "description"});
  if (root.has("units")) {
    const Node units = root.at("units");
    units.only({"length", "angle"});
    if (units.string_or("length", "mm") != "mm") units.at("length").fail("lengths must be in mm");
    if (units.string_or("angle", "deg") != "deg") units.at("angle").fail("angles must be in deg");
  }

  Setup s;
  s.name = root.at("name").string();
  s.source_path = source_name;

  if (root.has("materials")) {
    const Node mats = root.at("materials");
    if (!mats.raw().is_object()) mats.fail("expected an object mapping names to materials");
    for (auto it = mats.raw().begin(); it != mats.raw().end(); ++it)
      // Not mats.at(key): a key holding "\u0000" would be cut short there and find another member.
      s.materials.push_back(read_material(it.key(), Node(it.value(), mats.path() + "." + json_reader::printable(it.key()), source_name)));
  }

  const Node bodies = root.at("bodies");
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    const Node b = bodies.at(i);
    b.only({"name", "role", "shapes"});
    Body body;
    body.name = b.at("name").name();
    body.role = b.string_or("role", "");
    if (b.has("shapes")) {
      const Node shapes = b.at("shapes");
      for (std::size_t k = 0; k < shapes.size(); ++k) body.shapes.push_back(read_shape(shapes.at(k), base_dir));
    }
    s.bodies.push_back(std::move(body));
  }
  require_unique(s.bodies, bodies, "body");
  if (s.bodies.empty() || s.bodies.front().name != "chamber")
    bodies.fail("the first body must be the root, named 'chamber'");

  const Node joints = root.at("joints");
  for (std::size_t i = 0; i < joints.size(); ++i) s.joints.push_back(read_joint(joints.at(i)));
  require_unique(s.joints, joints, "joint");

  if (root.has("frames")) {
    const Node frames = root.at("frames");
    for (std::size_t i = 0; i < frames.size(); ++i) {
      const Node f = frames.at(i);
      f.only({"name", "body", "origin"});
      s.frames.push_back({f.at("name").name(), f.at("body").name(), origin_or_identity(f, "origin")});
    }
    require_unique(s.frames, frames, "frame");
  }

  s.camera = read_camera(root.at("camera"));
  s.marker = read_marker(root.at("marker"));
  if (root.has("lights")) {
    const Node lights = root.at("lights");
    for (std::size_t i = 0; i < lights.size(); ++i) s.lights.push_back(read_light(lights.at(i)));
    require_unique(s.lights, lights, "light");
  }

  validate_references(s, root);
  validate_tree(s, root);
  if (root.has("collision")) s.collision = read_collision(root.at("collision"), s);
  if (root.has("actuators")) s.actuators = read_actuators(root.at("actuators"), s);
  for (Body& b : s.bodies)
    if (b.name == s.marker.body) add_marker_shapes(s.marker, b);
  if (!s.find_frame("marker")) s.frames.push_back({"marker", s.marker.body, Eigen::Isometry3d::Identity()});
  return s;
}

const char* to_string(DriveType drive) { return drive == DriveType::Stepper ? "stepper" : "stick_slip"; }

const Actuator* Setup::find_actuator(const std::string& joint) const {
  for (const Actuator& a : actuators)
    if (a.joint == joint) return &a;
  return nullptr;
}

Setup load_setup(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw InvalidInput(path + ": is a folder, not a set-up file");
  std::ifstream in(path);
  if (!in) throw InvalidInput(path + ": cannot read the set-up file");
  std::stringstream text;
  text << in.rdbuf();
  const std::string base = std::filesystem::path(path).parent_path().string();
  return parse_setup(text.str(), base.empty() ? "." : base, path);
}

}  // namespace semtwin
