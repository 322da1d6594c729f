// semtwin.Station, semtwin.SimulatedPlant, semtwin.TextProtocolActuators: architecture B's
// actuators and closed-loop controller (control/). Conversions only; every call that waits
// releases the GIL, so a UI thread can read state() and press emergency_stop() meanwhile.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <map>
#include <string>

#include "bindings.hpp"
#include "control/station.hpp"
#include "core/error.hpp"
#include "joint_values.hpp"
#include "sensor/ir_camera_model.hpp"

namespace py = pybind11;

namespace semtwin::python {
namespace {

using namespace semtwin::control;

py::object named_or_none(const KinematicTree& tree, const std::optional<Configuration>& q) {
  if (!q || q->size() != tree.dof()) return py::none();
  return py::cast(named(tree, *q));
}

// The simulated camera's model from {name: value}, names as simulate_ir_capture's arguments; the
// names not given keep `base`'s values. An unknown name or a value of the wrong type is refused.
IrCameraModel camera_model(const py::dict& given, IrCameraModel m) {
  const std::map<std::string, double*> reals = {
      {"blur_sigma_px", &m.blur_sigma_px}, {"vignetting", &m.vignetting}, {"gain", &m.gain},
      {"black_level", &m.black_level}, {"shot_noise", &m.shot_noise}, {"read_noise", &m.read_noise},
      {"line_jitter_px", &m.line_jitter_px}, {"gamma", &m.gamma}, {"blur_along_lines_px", &m.blur_along_lines_px},
      {"fixed_pattern_gain", &m.fixed_pattern_gain}, {"interlace_offset_px", &m.interlace_offset_px},
      {"knee", &m.knee}, {"knee_slope", &m.knee_slope}};
  for (const auto& [key, value] : given) {
    const std::string name = py::str(key);
    try {
      if (const auto r = reals.find(name); r != reals.end()) {
        *r->second = value.cast<double>();
      } else if (name == "jpeg_quality") {
        m.jpeg_quality = value.cast<int>();
      } else if (name == "pattern_seed" || name == "seed") {
        (name == "seed" ? m.seed : m.pattern_seed) = value.cast<std::uint64_t>();
      } else {
        throw InvalidInput("Station: camera_model has no parameter '" + name +
                           "' (expected simulate_ir_capture's: gamma, vignetting, blur_sigma_px, ...)");
      }
    } catch (const py::cast_error&) {
      throw InvalidInput("Station: camera_model['" + name + "'] is not a number");
    }
  }
  // Checked now rather than at the first frame of a move.
  try {
    check_camera_model(m);
  } catch (const InvalidInput& e) {
    throw InvalidInput(std::string("Station: camera_model: ") + e.what());
  }
  return m;
}

py::dict result_dict(const KinematicTree& tree, const StationResult& s) {
  const ControlResult& r = s.control;
  py::dict d;
  d["status"] = to_string(r.status);
  d["reason"] = r.reason;
  d["setpoint"] = named_or_none(tree, r.setpoint);
  d["goal"] = named_or_none(tree, r.goal);
  d["measured"] = named_or_none(tree, r.measured);
  d["error"] = named_or_none(tree, r.error);
  d["blocked"] = r.blocked_a.empty() ? py::object(py::none()) : py::object(py::make_tuple(r.blocked_a, r.blocked_b));
  d["steps"] = r.steps;
  d["frames"] = r.frames;
  d["moves"] = r.moves;
  d["interruptions"] = r.interruptions;
  d["time_s"] = r.time_s;
  d["truth"] = named_or_none(tree, s.truth);
  d["open_loop"] = named_or_none(tree, s.open_loop);
  d["open_loop_steps"] = s.open_loop_steps;
  return d;
}

std::vector<std::string> names_of(const KinematicTree& tree, const std::vector<int>& idx) {
  std::vector<std::string> out;
  for (int i : idx) out.push_back(tree.joint_names()[i]);
  return out;
}

py::dict status_dict(const AxisStatus& s) {
  py::dict d;
  d["state"] = to_string(s.state);
  d["counted_steps"] = s.counted_steps;
  d["message"] = s.message;
  return d;
}

}  // namespace

void bind_control(py::module_& m) {
  py::class_<Actuators>(m, "Actuators",
                        "The motorised joints of a set-up (its 'actuators'), driven in steps: move_steps, move_to "
                        "(by counted steps), stop, emergency_stop, status.")
      .def_property_readonly("joints", [](const Actuators& a) {
        std::vector<std::string> out;
        for (const Axis& x : a.axes()) out.push_back(x.joint);
        return out;
      })
      .def("axis", [](const Actuators& a, const std::string& joint) {
        const Axis& x = a.axis(joint);
        py::dict d;
        d["joint"] = x.joint;
        d["drive"] = to_string(x.actuator.drive);
        d["step"] = x.step;
        d["limits"] = py::make_tuple(x.lower, x.upper);
        d["steps_per_s"] = x.actuator.steps_per_s;
        d["max_steps_per_command"] = x.actuator.max_steps_per_command;
        d["channel"] = x.actuator.channel;
        d["unit"] = x.unit;
        return d;
      }, py::arg("joint"))
      .def("move_steps", [](Actuators& a, const std::string& joint, long long steps) {
        py::gil_scoped_release release;
        a.move_steps(joint, steps);
      }, py::arg("joint"), py::arg("steps"))
      .def("move_to", [](Actuators& a, const std::string& joint, double target) {
        py::gil_scoped_release release;
        a.move_to(joint, target);
      }, py::arg("joint"), py::arg("target"), "By counted steps (open loop); waits until it has ended.")
      .def("stop", [](Actuators& a, const std::string& joint) {
        py::gil_scoped_release release;
        a.stop(joint);
      }, py::arg("joint"))
      .def("emergency_stop", [](Actuators& a) {
        py::gil_scoped_release release;
        a.emergency_stop();
      })
      .def("reset", [](Actuators& a) {
        py::gil_scoped_release release;
        a.reset();
      })
      .def("status", [](Actuators& a, const std::string& joint) {
        AxisStatus s;
        {
          py::gil_scoped_release release;
          s = a.status(joint);
        }
        return status_dict(s);
      }, py::arg("joint"), "{state: idle/moving/done/fault, counted_steps, message}")
      .def("counted_value", [](Actuators& a, const std::string& joint) {
        py::gil_scoped_release release;
        return a.counted_value(joint);
      }, py::arg("joint"))
      .def("wait", [](Actuators& a, double seconds) {
        py::gil_scoped_release release;
        a.wait_s(seconds);
      }, py::arg("seconds"), "Lets time pass on the actuators' clock (simulated: advances it).")
      .def_property_readonly("now_s", [](Actuators& a) { return a.now_s(); });

  py::class_<SimulatedPlant, Actuators>(m, "SimulatedPlant",
                                        "The simulated plant: stick-slip channels and steppers with backlash, drift "
                                        "and latency; its truth is hidden from the controller.")
      .def(py::init([](const Setup& setup, std::uint64_t seed, const std::optional<JointValues>& start, double latency_s) {
             PlantOptions o;
             o.seed = seed;
             o.latency_s = latency_s;
             const KinematicTree tree(setup);
             return std::make_unique<SimulatedPlant>(setup, configuration(tree, start.value_or(JointValues{})), o);
           }),
           py::arg("setup"), py::arg("seed") = 1, py::arg("start") = py::none(), py::arg("latency_s") = PlantOptions{}.latency_s)
      .def_property_readonly("truth", [](const SimulatedPlant& p) { return named(p.kinematics(), p.truth()); });

  py::class_<TextProtocolActuators, Actuators>(m, "TextProtocolActuators",
                                               "A real controller over the text protocol of docs/control.md, at "
                                               "tcp:HOST:PORT or serial:PATH[:BAUD].")
      .def(py::init([](const Setup& setup, const std::string& spec, double reply_timeout_s) {
             TextProtocolOptions o;
             o.reply_timeout_s = reply_timeout_s;
             py::gil_scoped_release release;
             return std::make_unique<TextProtocolActuators>(setup, spec, o);
           }),
           py::arg("setup"), py::arg("spec"), py::arg("reply_timeout_s") = TextProtocolOptions{}.reply_timeout_s)
      .def_property_readonly("controller_name", &TextProtocolActuators::controller_name)
      .def_property_readonly("failure", &TextProtocolActuators::failure);

  py::class_<Station>(m, "Station",
                      "Architecture B: actuators, a camera and the closed-loop controller over them (and, simulated, a "
                      "dead-reckoning plant for comparison). go_to(values) moves the stage to the set-point.")
      .def(py::init([](const Setup& setup, const std::string& plant, const std::optional<JointValues>& start,
                       const std::string& camera, const std::string& log_path, double tolerance_mm,
                       double tolerance_deg, int max_moves, int timeout_frames, int settle_frames,
                       bool watch_while_moving, double max_lost_s, double max_low_confidence_s, double clearance_mm,
                       bool dead_reckoning, bool fast_painter, int register_frames, double speed_scale,
                       double depth_bias_sigma_mm, const std::optional<py::dict>& camera_model_given) {
             StationOptions o;
             if (camera_model_given) {
               if (plant.rfind("sim", 0) != 0)
                 throw InvalidInput("Station: camera_model is the simulated plant's camera; plant '" + plant +
                                    "' has a real one");
               o.sim_camera.camera = camera_model(*camera_model_given, o.sim_camera.camera);
             }
             o.plant = plant;
             o.camera = camera;
             o.control.log_path = log_path;
             o.control.tolerance_mm = tolerance_mm;
             o.control.tolerance_deg = tolerance_deg;
             o.control.max_moves = max_moves;
             o.control.timeout_frames = timeout_frames;
             o.control.settle_frames = settle_frames;
             o.control.watch_while_moving = watch_while_moving;
             o.control.max_lost_s = max_lost_s;
             o.control.max_low_confidence_s = max_low_confidence_s;
             o.control.clearance_mm = clearance_mm;
             o.control.depth_bias_sigma_mm = depth_bias_sigma_mm;
             o.control.measurement.register_frames = register_frames;
             o.dead_reckoning = dead_reckoning;
             if (fast_painter) {
               o.sim_camera.painter.pixel_samples = 2;
               o.sim_camera.painter.bounce_samples = 1;
               o.sim_camera.moving_painter = o.sim_camera.painter;
             }
             if (!(speed_scale > 0)) throw InvalidInput("Station: speed_scale must be positive");
             Setup s = setup;
             for (Actuator& a : s.actuators) a.steps_per_s *= speed_scale;
             const KinematicTree tree(s);
             const Configuration q = configuration(tree, start.value_or(JointValues{}));
             py::gil_scoped_release release;
             return std::make_unique<Station>(s, q, o);
           }),
           py::arg("setup"), py::arg("plant") = "sim", py::arg("start") = py::none(), py::arg("camera") = "",
           py::arg("log_path") = "", py::arg("tolerance_mm") = ControlOptions{}.tolerance_mm,
           py::arg("tolerance_deg") = ControlOptions{}.tolerance_deg, py::arg("max_moves") = ControlOptions{}.max_moves,
           py::arg("timeout_frames") = ControlOptions{}.timeout_frames,
           py::arg("settle_frames") = ControlOptions{}.settle_frames,
           py::arg("watch_while_moving") = true, py::arg("max_lost_s") = ControlOptions{}.max_lost_s,
           py::arg("max_low_confidence_s") = ControlOptions{}.max_low_confidence_s,
           py::arg("clearance_mm") = ControlOptions{}.clearance_mm, py::arg("dead_reckoning") = true,
           py::arg("fast_painter") = false, py::arg("register_frames") = MeasurementOptions{}.register_frames,
           py::arg("speed_scale") = 1.0, py::arg("depth_bias_sigma_mm") = ControlOptions{}.depth_bias_sigma_mm,
           py::arg("camera_model") = py::none(),
           "plant: sim, sim:SEED, tcp:HOST:PORT, serial:PATH[:BAUD] (a real one needs camera, a frame source); start: "
           "where the stage is (home for joints not named); fast_painter: the simulated camera renders coarser (tests); "
           "speed_scale multiplies every actuator's steps per second; depth_bias_sigma_mm: the mapping's depth bias "
           "along the line of sight that the loop weighs the steps against (1 sigma, and its change between set-points); "
           "camera_model: the simulated camera's parameters ({name: value}, simulate_ir_capture's names; the others "
           "keep the simulated camera's defaults), e.g. a camera drawn from a family the set-up does not describe.")
      .def("go_to", [](Station& s, const JointValues& values) {
        StationResult r;
        {
          py::gil_scoped_release release;
          r = s.go_to(values);
        }
        return result_dict(s.controller().kinematics(), r);
      }, py::arg("values"),
         "Moves to the set-point (named joints; the others keep the last set-point's). {status: reached/refused/"
         "stopped/timeout, reason, setpoint, goal, measured, error, blocked (pair or None), steps, frames, moves, "
         "time_s, truth, open_loop, open_loop_steps}.")
      .def("emergency_stop", [](Station& s) { s.controller().emergency_stop(); },
           "From any thread: the motion stops at the next frame; set-points are refused until reset_emergency().")
      .def("reset_emergency", [](Station& s) {
        py::gil_scoped_release release;
        s.controller().reset_emergency();
      })
      .def_property_readonly("emergency", [](Station& s) { return s.controller().emergency(); })
      .def("state", [](Station& s) {
        const LoopState st = s.controller().state();
        const KinematicTree& tree = s.controller().kinematics();
        py::dict d;
        d["phase"] = st.phase;
        d["message"] = st.message;
        d["goal"] = named_or_none(tree, st.goal);
        d["estimate"] = named_or_none(tree, st.estimate);
        d["error"] = named_or_none(tree, st.error);
        return d;
      }, "{phase: idle/planning/moving/settling/settled/stopped, message, goal, estimate, error}; any thread.")
      .def("log_tail", [](Station& s, std::size_t lines) { return s.controller().log().tail(lines); },
           py::arg("lines") = 20)
      .def_property_readonly("log_path", [](Station& s) { return s.controller().log().path(); })
      .def_property_readonly("closed_loop_joints", [](Station& s) {
        return names_of(s.controller().kinematics(), s.controller().closed_loop_joints());
      })
      .def_property_readonly("open_loop_joints", [](Station& s) {
        return names_of(s.controller().kinematics(), s.controller().open_loop_joints());
      })
      .def_property_readonly("estimate", [](Station& s) { return named(s.controller().kinematics(), s.controller().estimate()); })
      .def_property_readonly("simulated", &Station::simulated)
      .def_property_readonly("truth", [](Station& s) { return named(s.controller().kinematics(), s.truth()); },
                             "Simulated only: the plant's true configuration (never the controller's input).")
      .def_property_readonly("open_loop_truth", [](Station& s) { return named(s.controller().kinematics(), s.open_loop_truth()); })
      .def("cover_marker_from", [](Station& s, double t_s) {
        if (!s.simulated_camera()) throw InvalidInput("cover_marker_from: only the simulated camera can be covered");
        s.simulated_camera()->cover_marker_from(t_s);
      }, py::arg("t_s"), "Simulated: something covers the marker from this time on the plant's clock.")
      .def_property_readonly("now_s", [](Station& s) { return s.actuators().now_s(); });
}

}  // namespace semtwin::python
