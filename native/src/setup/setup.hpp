// The set-up description: everything semtwin knows about one SEM chamber (bodies, joints, camera,
// marker, lights), read from a JSON file and validated. Lengths are millimetres and angles degrees,
// as in the file; poses are named by what they map (parent_from_child).
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "image/tone_response.hpp"

namespace semtwin {

struct Material {
  std::string name;
  Eigen::Vector3d color{0.8, 0.8, 0.8};  // linear RGB in [0, 1]
  double roughness = 0.5;
  double metallic = 0.0;
  double emission = 0.0;  // emission strength (W/m² in Blender's sense), 0 for none
};

enum class ShapeType { Box, Cylinder, Cone, Sphere, Mesh };

// One solid of a body, placed in the body's frame. Primitives are centred on their own origin;
// cylinders and cones run along their local z.
struct Shape {
  ShapeType type = ShapeType::Box;
  Eigen::Vector3d size{1, 1, 1};  // box: x, y, z extents
  double radius = 0.5;            // cylinder, sphere; cone: radius at -z/2
  double radius_top = 0.0;        // cone: radius at +z/2
  double height = 1.0;            // cylinder, cone
  std::string mesh_file;          // mesh: absolute path (resolved against the set-up file)
  double mesh_scale = 1.0;        // mesh: file units to mm
  Eigen::Isometry3d body_from_shape = Eigen::Isometry3d::Identity();
  std::string material;  // name in Setup::materials
};

struct Body {
  std::string name;
  std::string role;  // free label used by tools: "chamber", "stage", "manipulator", "marker", ...
  std::vector<Shape> shapes;
};

enum class JointType { Fixed, Prismatic, Revolute };

// A joint carries its child body on its parent body:
//   parent_from_child = parent_from_joint * motion(axis, value)
// Movable joints have limits, a step (the actuator's resolution) and a home value.
struct Joint {
  std::string name;  // "body.joint", e.g. "stage.x"
  JointType type = JointType::Fixed;
  std::string parent;  // body name ("chamber" is the root)
  std::string child;   // body name
  Eigen::Isometry3d parent_from_joint = Eigen::Isometry3d::Identity();
  Eigen::Vector3d axis{0, 0, 1};  // unit, in the joint frame
  double lower = 0, upper = 0;    // mm or degrees
  double step = 0;                // mm or degrees; values are lower + k * step
  double home = 0;
  bool wraps = false;  // revolute joint with a full turn of travel: values are taken modulo 360
  bool movable() const { return type != JointType::Fixed; }
  const char* unit() const { return type == JointType::Revolute ? "deg" : "mm"; }
};

// A named frame fixed to a body: probe tips, the marker's origin, points to measure between.
struct Frame {
  std::string name;
  std::string body;
  Eigen::Isometry3d body_from_frame = Eigen::Isometry3d::Identity();
};

// Pinhole camera with OpenCV's conventions: camera frame x right, y down, z forward; pixel
// centres at integer coordinates, so a centred principal point is ((W-1)/2, (H-1)/2).
struct Camera {
  std::string name;
  std::string body;  // body the camera is mounted on
  Eigen::Isometry3d body_from_camera = Eigen::Isometry3d::Identity();
  int width = 0, height = 0;
  double focal_length_mm = 0;
  Eigen::Vector2d pixel_pitch_mm{0, 0};
  Eigen::Vector2d principal_point_px{0, 0};
  std::array<double, 5> distortion{0, 0, 0, 0, 0};  // k1 k2 p1 p2 k3 (OpenCV's order)
  double frame_rate_hz = 0;
  double clip_start_mm = 1, clip_end_mm = 1000;
  // How the camera encodes radiance in its pixel values (its photometric calibration): photometric
  // alignment compares the twin's render and the frame on linear radiance.
  ToneResponse response = ToneResponse::srgb();
  Eigen::Vector2d sensor_size_mm() const {
    return {width * pixel_pitch_mm.x(), height * pixel_pitch_mm.y()};
  }
  Eigen::Matrix3d K() const;
};

// The optical marker: a square plate with a grid of cubes on its top face. Its frame has its origin
// at the centre of the plate's top face, z out of the plate, x and y along the plate's edges.
struct Marker {
  std::string body;  // the body whose shapes the marker's geometry is added to
  Eigen::Vector3d plate{10, 10, 1.96};
  int rows = 3, cols = 3;
  double cube_size = 1.0, cube_gap = 1.0;
  std::string plate_material, cube_material;
  // Centres of the cubes' top faces, in the marker frame (mm), row-major from -x,-y.
  std::vector<Eigen::Vector3d> cube_top_centres() const;
  // The plate's top-face corners, in the marker frame (mm), counter-clockwise from (-x, -y).
  std::array<Eigen::Vector3d, 4> plate_corners() const;
};

enum class LightType { Point, Area, Spot };

struct Light {
  std::string name;
  LightType type = LightType::Point;
  std::string body;
  Eigen::Isometry3d body_from_light = Eigen::Isometry3d::Identity();  // shines along its +z
  double power_w = 1.0;
  double size_mm = 1.0;
  Eigen::Vector3d color{1, 1, 1};
};

// Which body pairs the collision world checks and when it warns. A joint's two sides are never
// checked against each other (they touch by construction); `allowed` lists further pairs that are
// rigidly joined or always in contact by design, each with the reason. Every other pair is checked,
// and warns when closer than its entry in `warnings` or else warning_distance_mm.
struct BodyPair {
  std::string a, b;
  std::string reason;  // allow-list only: why the pair may touch
  double distance_mm = 0;  // warnings only: the pair's warning distance
};

struct CollisionSettings {
  double warning_distance_mm = 0.5;  // default proximity warning distance
  std::vector<BodyPair> allowed;
  std::vector<BodyPair> warnings;
};

// A motorised joint (architecture B: the twin's configuration is the real actuators' set-point).
// Joints not listed are moved by hand. Step size and limits are the joint's own.
enum class DriveType { Stepper, StickSlip };
const char* to_string(DriveType drive);
struct Actuator {
  std::string joint;                 // a movable joint
  DriveType drive = DriveType::Stepper;
  double steps_per_s = 1000;         // how fast the controller makes it step
  int max_steps_per_command = 1000;  // the largest single command the controller may send
  std::string channel;               // the controller's own name for the axis (text protocol); default the joint's
  // How far a move by counted steps may end from where the steps say (1 sigma, the drive's
  // datasheet or a measurement): a fraction of the travel (pitch error, a stick-slip step's
  // spread; default 1 % for a stepper, 30 % for stick-slip) and, when a move reverses the last
  // one's direction, this many steps more (backlash). A stepper's travel error is its pitch error
  // (the same both ways, out and back cancels); a stick-slip channel's differs by direction and
  // from step to step. And how fast the joint may drift while the drive stands (thermal, creep).
  double travel_error = 0.01;        // (the set-up reader's default for a stick-slip drive: 0.3)
  double reversal_error_steps = 0;
  double drift_per_s = 0;            // joint units (mm or degrees) per second, 1 sigma
};

struct Setup {
  std::string name;
  std::string source_path;  // file it was read from, empty if from a string
  std::vector<Material> materials;
  std::vector<Body> bodies;  // bodies[0] is the root, "chamber"
  std::vector<Joint> joints;
  std::vector<Frame> frames;
  Camera camera;
  Marker marker;
  std::vector<Light> lights;
  CollisionSettings collision;
  std::vector<Actuator> actuators;  // empty: nothing motorised

  const Actuator* find_actuator(const std::string& joint) const;

  const Body* find_body(const std::string& name) const;
  const Joint* find_joint(const std::string& name) const;
  const Material* find_material(const std::string& name) const;
  const Frame* find_frame(const std::string& name) const;
};

// Reads and validates a set-up description. Throws InvalidInput naming the file, the field (as a
// JSON path such as joints[3].limits) and what is wrong with it.
Setup load_setup(const std::string& path);
Setup parse_setup(const std::string& json_text, const std::string& base_dir = ".",
                  const std::string& source_name = "<string>");

// Rotation from roll, pitch, yaw in degrees about the fixed x, y, z axes: R = Rz(yaw) Ry(pitch) Rx(roll).
Eigen::Matrix3d rotation_from_rpy_deg(const Eigen::Vector3d& rpy_deg);

}  // namespace semtwin
