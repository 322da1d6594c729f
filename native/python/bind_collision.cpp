#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "collision/collision_world.hpp"
#include "collision/mesh_loader.hpp"
#include "collision/motion_limit.hpp"
#include "core/error.hpp"

namespace py = pybind11;

namespace semtwin::python {

namespace {

using Values = std::map<std::string, double>;

// Joint values travel as {name: value}; joints not named keep the world's current values.
Configuration configuration(const CollisionWorld& w, const Values& values) {
  return w.kinematics().with(w.configuration(), values);
}

Values named(const CollisionWorld& w, const Configuration& q) {
  Values out;
  for (int i = 0; i < w.kinematics().dof(); ++i) out[w.kinematics().joint_names()[i]] = q[i];
  return out;
}

// The state to query: the current one, or the given joints on top of it (the world is not moved).
CollisionWorld::State state_for(const CollisionWorld& w, const std::optional<Values>& joints) {
  return joints ? w.pose(configuration(w, *joints)) : w.state();
}

// A measurement end: a frame or body name, or a point (three numbers, chamber mm).
MeasureTarget measure_target(const CollisionWorld& w, const py::object& o) {
  if (py::isinstance<py::str>(o)) return w.target(o.cast<std::string>());
  const py::array_t<double> a = py::array_t<double, py::array::forcecast>::ensure(o);
  if (!a || a.size() != 3) throw InvalidInput("a measured end is a frame or body name, or three coordinates (mm)");
  MeasureTarget t;
  t.point = Eigen::Vector3d(a.at(0), a.at(1), a.at(2));
  return t;
}

using NamePair = std::pair<std::string, std::string>;

std::vector<NamePair> pair_names(const CollisionWorld& w, const std::vector<std::pair<int, int>>& pairs) {
  std::vector<NamePair> out;
  for (const auto& [a, b] : pairs) out.emplace_back(w.body_names()[a], w.body_names()[b]);
  return out;
}

// MotionLimit with body indices and the configuration vector turned into names and a dict.
struct PyMotionLimit {
  Values configuration;
  double fraction;
  bool reached;
  std::optional<NamePair> stopped_by;
  double distance_mm;
  bool exhausted;
  std::vector<NamePair> start_collisions;
  int distance_queries;
};

PyMotionLimit named_limit(const CollisionWorld& w, const MotionLimit& r) {
  PyMotionLimit n{named(w, r.q), r.fraction, r.reached, std::nullopt, r.distance_mm, r.exhausted,
                     pair_names(w, r.start_collisions), r.distance_queries};
  if (r.stopped_a >= 0) n.stopped_by = NamePair(w.body_names()[r.stopped_a], w.body_names()[r.stopped_b]);
  return n;
}

}  // namespace

void bind_collision(py::module_& m) {
  m.def(
      "load_mesh",
      [](const std::string& path, double scale) {
        const TriangleMesh mesh = load_mesh(path, scale);
        Eigen::Matrix<double, Eigen::Dynamic, 3> vertices(mesh.vertices.size(), 3);
        for (std::size_t i = 0; i < mesh.vertices.size(); ++i) vertices.row(i) = mesh.vertices[i].transpose();
        Eigen::Matrix<int, Eigen::Dynamic, 3> triangles(mesh.triangles.size(), 3);
        for (std::size_t i = 0; i < mesh.triangles.size(); ++i)
          triangles.row(i) << mesh.triangles[i][0], mesh.triangles[i][1], mesh.triangles[i][2];
        return py::make_tuple(vertices, triangles);
      },
      py::arg("path"), py::arg("scale") = 1.0,
      "(vertices N x 3, triangles M x 3 vertex indices) of an STL, OBJ or PLY file as the collision world reads "
      "it (polygons split into fans, coordinates times scale). ValueError naming the file when it cannot be read.");

  py::class_<PairDistance>(m, "PairDistance",
                           "Distance between two bodies (mm, chamber frame). When they collide: distance 0, "
                           "point_a == point_b a point of contact, depth_mm FCL's penetration estimate.")
      .def_readonly("body_a", &PairDistance::body_a)
      .def_readonly("body_b", &PairDistance::body_b)
      .def_readonly("distance_mm", &PairDistance::distance_mm)
      .def_readonly("colliding", &PairDistance::colliding)
      .def_readonly("depth_mm", &PairDistance::depth_mm)
      .def_readonly("point_a", &PairDistance::point_a)
      .def_readonly("point_b", &PairDistance::point_b)
      .def("__repr__", [](const PairDistance& d) {
        return "<PairDistance " + d.body_a + " - " + d.body_b + ": " + std::to_string(d.distance_mm) + " mm" +
               (d.colliding ? " COLLIDING>" : ">");
      });

  py::class_<ProximityWarning>(m, "ProximityWarning")
      .def_property_readonly("body_a", [](const ProximityWarning& w) { return w.pair.body_a; })
      .def_property_readonly("body_b", [](const ProximityWarning& w) { return w.pair.body_b; })
      .def_property_readonly("distance_mm", [](const ProximityWarning& w) { return w.pair.distance_mm; })
      .def_property_readonly("colliding", [](const ProximityWarning& w) { return w.pair.colliding; })
      .def_property_readonly("point_a", [](const ProximityWarning& w) { return w.pair.point_a; })
      .def_property_readonly("point_b", [](const ProximityWarning& w) { return w.pair.point_b; })
      .def_readonly("warning_distance_mm", &ProximityWarning::warning_distance_mm)
      .def("__repr__", [](const ProximityWarning& w) {
        return "<ProximityWarning " + w.pair.body_a + " - " + w.pair.body_b + ": " + std::to_string(w.pair.distance_mm) +
               " mm < " + std::to_string(w.warning_distance_mm) + " mm>";
      });

  py::class_<Measurement>(m, "Measurement", "A distance readout (mm) and its two end points (chamber frame).")
      .def_readonly("distance_mm", &Measurement::distance_mm)
      .def_readonly("point_a", &Measurement::point_a)
      .def_readonly("point_b", &Measurement::point_b)
      .def_readonly("inside", &Measurement::inside);

  py::class_<PyMotionLimit>(m, "MotionLimit",
                               "Result of CollisionWorld.limit_motion: the furthest collision-free configuration.")
      .def_readonly("configuration", &PyMotionLimit::configuration, "{joint: value} to move to.")
      .def_readonly("fraction", &PyMotionLimit::fraction, "How far along the straight joint-space path, 0 to 1.")
      .def_readonly("reached", &PyMotionLimit::reached, "True if nothing stopped the motion.")
      .def_readonly("stopped_by", &PyMotionLimit::stopped_by, "(body_a, body_b) that stopped it, or None.")
      .def_readonly("distance_mm", &PyMotionLimit::distance_mm, "The stopping pair's distance where it stopped.")
      .def_readonly("exhausted", &PyMotionLimit::exhausted,
                    "Stopped (conservatively) because a pair needed too many steps, not at contact.")
      .def_readonly("start_collisions", &PyMotionLimit::start_collisions,
                    "Pairs colliding at the start: not checked, so that the motion can separate them.")
      .def_readonly("distance_queries", &PyMotionLimit::distance_queries)
      .def("__repr__", [](const PyMotionLimit& r) {
        return "<MotionLimit fraction=" + std::to_string(r.fraction) +
               (r.stopped_by ? " stopped by " + r.stopped_by->first + " - " + r.stopped_by->second : std::string(" reached")) +
               ">";
      });

  py::class_<CollisionWorld>(m, "CollisionWorld",
                             "The set-up's bodies as exact solids, posed by the kinematics. Joint values are "
                             "dicts {name: mm or degrees}; joints not named keep the world's current values. "
                             "Queries taking `joints` evaluate there without moving the world.")
      .def(py::init([](const Setup& setup, double frustum_tolerance_mm) {
             CollisionWorldOptions o;
             o.frustum_tolerance_mm = frustum_tolerance_mm;
             return CollisionWorld(setup, o);
           }),
           py::arg("setup"), py::arg("frustum_tolerance_mm") = 0.01)
      .def_property_readonly("body_names", &CollisionWorld::body_names)
      .def_property_readonly("joint_names", [](const CollisionWorld& w) { return w.kinematics().joint_names(); })
      .def_property_readonly("moving_bodies",
                             [](const CollisionWorld& w) {
                               std::vector<std::string> out;
                               for (int b : w.moving_bodies()) out.push_back(w.body_names()[b]);
                               return out;
                             })
      .def_property_readonly("checked_pairs", [](const CollisionWorld& w) { return pair_names(w, w.checked_pairs()); })
      .def_property_readonly("excluded_pairs",
                             [](const CollisionWorld& w) {
                               py::list out;
                               for (const auto& e : w.excluded_pairs())
                                 out.append(py::make_tuple(w.body_names()[e.a], w.body_names()[e.b], e.reason));
                               return out;
                             },
                             "(body_a, body_b, reason) for every pair that is never checked.")
      .def(
          "warning_distance",
          [](const CollisionWorld& w, const std::string& a, const std::string& b) {
            return w.warning_distance(w.body_index(a), w.body_index(b));
          },
          py::arg("body_a"), py::arg("body_b"))
      .def_property_readonly("configuration", [](const CollisionWorld& w) { return named(w, w.configuration()); })
      .def(
          "set_configuration",
          [](CollisionWorld& w, const Values& joints) {
            w.set_configuration(configuration(w, joints));
            return named(w, w.configuration());
          },
          py::arg("joints"),
          "Poses the world; ValueError (NaN, out of limits, unknown joint) leaves the last valid state.")
      .def(
          "colliding_pairs",
          [](const CollisionWorld& w, const std::optional<Values>& joints) {
            return w.colliding_pairs(state_for(w, joints));
          },
          py::arg("joints") = std::nullopt, "Checked pairs in contact.")
      .def(
          "distance",
          [](const CollisionWorld& w, const std::string& a, const std::string& b, const std::optional<Values>& joints) {
            return w.distance(w.body_index(a), w.body_index(b), state_for(w, joints));
          },
          py::arg("body_a"), py::arg("body_b"), py::arg("joints") = std::nullopt,
          "Distance and closest points of any two bodies (checked or not).")
      .def(
          "distances",
          [](const CollisionWorld& w, double threshold_mm, const std::optional<std::vector<std::pair<std::string, std::string>>>& pairs,
             const std::optional<Values>& joints) {
            const CollisionWorld::State s = state_for(w, joints);
            if (!pairs) return w.distances_below(threshold_mm, s);
            std::vector<PairDistance> out;
            for (const auto& [a, b] : *pairs) {
              PairDistance d = w.distance(w.body_index(a), w.body_index(b), s);
              if (d.distance_mm < threshold_mm || d.colliding) out.push_back(d);
            }
            return out;
          },
          py::arg("threshold_mm") = std::numeric_limits<double>::infinity(), py::arg("pairs") = std::nullopt,
          py::arg("joints") = std::nullopt,
          "Checked pairs (or the given (a, b) pairs) closer than the threshold; checked pairs come nearest first.")
      .def(
          "clearance",
          [](const CollisionWorld& w, const std::string& body, const std::optional<Values>& joints) {
            return w.clearance(w.body_index(body), state_for(w, joints));
          },
          py::arg("body"), py::arg("joints") = std::nullopt, "The body's nearest checked partner (body_b).")
      .def(
          "clearances",
          [](const CollisionWorld& w, const std::optional<Values>& joints) {
            std::map<std::string, PairDistance> out;
            for (const PairDistance& d : w.clearances(state_for(w, joints))) out[d.body_a] = d;
            return out;
          },
          py::arg("joints") = std::nullopt, "{moving body: its nearest checked partner}.")
      .def(
          "warnings",
          [](const CollisionWorld& w, const std::optional<Values>& joints) { return w.warnings(state_for(w, joints)); },
          py::arg("joints") = std::nullopt,
          "Checked pairs closer than their warning distance (collisions included), nearest first.")
      .def(
          "measure",
          [](const CollisionWorld& w, const py::object& a, const py::object& b, const std::optional<Values>& joints) {
            return w.measure(measure_target(w, a), measure_target(w, b), state_for(w, joints));
          },
          py::arg("a"), py::arg("b"), py::arg("joints") = std::nullopt,
          "Distance between two ends, each a frame name (its origin), a body name (its solid; 'frame:'/'body:' "
          "prefixes settle names that are both) or a chamber point [x, y, z] mm.")
      .def(
          "limit_motion",
          [](const CollisionWorld& w, const Values& target, const std::optional<Values>& start, double clearance_mm,
             double tolerance_mm, bool quantise) {
            MotionOptions o;
            o.clearance_mm = clearance_mm;
            o.tolerance_mm = tolerance_mm;
            o.quantise = quantise;
            const Configuration from = start ? configuration(w, *start) : w.configuration();
            const Configuration to = w.kinematics().with(from, target);
            return named_limit(w, limit_motion(w, from, to, o));
          },
          py::arg("target"), py::arg("start") = std::nullopt, py::arg("clearance_mm") = 0.0,
          py::arg("tolerance_mm") = 1e-3, py::arg("quantise") = true,
          "The furthest collision-free configuration on the straight joint-space path from `start` (default: "
          "the current configuration) towards `target` (joints not named stay at their start values). Does "
          "not move the world.")
      .def(
          "move",
          [](CollisionWorld& w, const Values& target, double clearance_mm, double tolerance_mm, bool quantise) {
            MotionOptions o;
            o.clearance_mm = clearance_mm;
            o.tolerance_mm = tolerance_mm;
            o.quantise = quantise;
            const MotionLimit r = limit_motion(w, w.configuration(), configuration(w, target), o);
            w.set_configuration(r.q);
            return named_limit(w, r);
          },
          py::arg("target"), py::arg("clearance_mm") = 0.0, py::arg("tolerance_mm") = 1e-3, py::arg("quantise") = true,
          "limit_motion from the current configuration, then the world moves to the result.");
}

}  // namespace semtwin::python
