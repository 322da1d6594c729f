// semtwin.LiveEngine: the live twin's capture, mapping and reference threads (live/live_engine.hpp).
// Conversions only; the threads never touch Python objects, and every call that waits releases
// the GIL.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <algorithm>

#include "array_conversions.hpp"
#include "bindings.hpp"
#include "core/error.hpp"
#include "frame_result_dict.hpp"
#include "joint_values.hpp"
#include "live/live_engine.hpp"

namespace py = pybind11;

namespace semtwin::python {
namespace {

// An engine owns its set-up, so that Python may drop the Setup it was made from.
struct PyLiveEngine {
  Setup setup;
  std::unique_ptr<live::LiveEngine> engine;
};

JointValues named_subset(const std::vector<std::string>& names, const Eigen::VectorXd& values) {
  JointValues out;
  for (std::size_t k = 0; k < names.size(); ++k) out[names[k]] = values[static_cast<Eigen::Index>(k)];
  return out;
}

py::dict live_dict(const live::LiveEngine& e, const live::LiveResult& r) {
  py::dict d = result_dict(e.kinematics(), r.frame);
  d["raw_joints"] = d["joints"];
  d["joints"] = named(e.kinematics(), r.joints);
  d["sequence"] = r.sequence;
  d["frame"] = r.frame_index;
  d["name"] = r.name;
  d["time_s"] = r.time_s;
  d["arrival_s"] = r.arrival_s;
  d["latency_ms"] = r.latency_ms;
  d["sigma"] = named_subset(e.solved_joints(), r.sigma);
  d["raw_sigma"] = named_subset(e.solved_joints(), r.raw_sigma);
  d["reference"] = r.reference;
  d["reference_joints"] = named(e.kinematics(), r.reference_joints);
  d["rest_probability"] = r.rest_probability;
  Eigen::MatrixX2d outline(r.outline_px.size(), 2);
  for (std::size_t i = 0; i < r.outline_px.size(); ++i) outline.row(static_cast<Eigen::Index>(i)) = r.outline_px[i].transpose();
  d["outline_px"] = outline;
  return d;
}

py::dict stats_dict(const live::LiveStats& s) {
  py::dict d;
  d["received"] = s.received;
  d["mapped"] = s.mapped;
  d["dropped"] = s.dropped;
  d["tracked"] = s.tracked;
  d["low_confidence"] = s.low_confidence;
  d["lost"] = s.lost;
  d["references"] = s.references;
  d["rate_hz"] = s.rate_hz;
  d["latency_p50_ms"] = s.latency_p50_ms;
  d["latency_p99_ms"] = s.latency_p99_ms;
  d["latency_max_ms"] = s.latency_max_ms;
  d["reference_ms"] = s.reference_ms;
  d["running"] = s.running;
  d["source_ended"] = s.source_ended;
  d["source_error"] = s.source_error;
  d["last_message"] = s.last_message;
  d["registration_frames_left"] = s.registration_frames_left;
  d["registered"] = s.registered;
  d["registration_offset_mm"] = s.registration_offset_mm;
  d["registration_rotation_deg"] = s.registration_rotation_deg;
  d["registration_spread_mm"] = s.registration_spread_mm;
  d["reference_pull"] = s.reference_pull;
  return d;
}

}  // namespace

void bind_live(py::module_& m) {
  m.def(
      "frame_source_info",
      [](const std::string& spec) {
        py::gil_scoped_release release;
        const std::unique_ptr<live::FrameSource> source = live::open_frame_source(spec);
        py::gil_scoped_acquire acquire;
        py::dict d;
        d["kind"] = live::to_string(source->kind());
        d["count"] = source->count();
        d["rate_hz"] = source->native_rate_hz();
        return d;
      },
      py::arg("spec"),
      "Opens a frame source and closes it again: {kind, count (-1: unknown), rate_hz (0: none of its own)}; "
      "ValueError naming it and why when it cannot be opened.");

  py::class_<PyLiveEngine>(m, "LiveEngine",
                           "The live twin: frames from a source (or push()) mapped on a worker thread, the newest "
                           "frame winning, references rendered natively beside it, joints through a motion filter. "
                           "Poll latest() / drain() / stats() from any thread.")
      .def(py::init([](const Setup& setup, const JointValues& start, double replay_rate_hz, bool lossless, bool filter,
                       double covariance_scale, double reference_drift_mm, double reference_drift_deg,
                       bool photometric, const std::optional<JointValues>& acceleration_density, bool response_exponent,
                       double rest_density_fraction, bool reference_pull) {
             auto p = std::make_unique<PyLiveEngine>();
             p->setup = setup;
             const KinematicTree tree(p->setup);
             live::LiveOptions o;
             o.replay_rate_hz = replay_rate_hz;
             o.lossless = lossless;
             o.filter = filter;
             o.rest_density_fraction = rest_density_fraction;
             o.covariance_scale = covariance_scale;
             o.reference_drift_mm = reference_drift_mm;
             o.reference_drift_deg = reference_drift_deg;
             o.reference_pull = reference_pull;
             o.mapper.photometric = photometric;
             o.mapper.photometric_alignment.response_exponent = response_exponent;
             o.mapper.surf.hessian_threshold = o.reference_hessian_threshold;
             if (acceleration_density) {
               const auto moving = tree.joints_moving("marker");
               o.acceleration_density.resize(static_cast<Eigen::Index>(moving.size()));
               for (std::size_t k = 0; k < moving.size(); ++k) {
                 const auto it = acceleration_density->find(moving[k]);
                 if (it == acceleration_density->end())
                   throw InvalidInput("LiveEngine: acceleration_density has no value for '" + moving[k] + "'");
                 o.acceleration_density[static_cast<Eigen::Index>(k)] = it->second;
               }
             }
             const Configuration q = configuration(tree, start);
             py::gil_scoped_release release;
             p->engine = std::make_unique<live::LiveEngine>(p->setup, q, o);
             return p;
           }),
           py::arg("setup"), py::arg("start") = JointValues{}, py::arg("replay_rate_hz") = 0.0,
           py::arg("lossless") = false, py::arg("filter") = true, py::arg("covariance_scale") = live::LiveOptions{}.covariance_scale,
           py::arg("reference_drift_mm") = live::LiveOptions{}.reference_drift_mm,
           py::arg("reference_drift_deg") = live::LiveOptions{}.reference_drift_deg, py::arg("photometric") = true,
           py::arg("acceleration_density") = py::none(),
           py::arg("response_exponent") = mapping::PhotometricOptions{}.response_exponent,
           py::arg("rest_density_fraction") = live::LiveOptions{}.rest_density_fraction,
           py::arg("reference_pull") = live::LiveOptions{}.reference_pull,
           "start: the configuration the frames begin near (home for joints not named); replay_rate_hz: recordings "
           "replayed at this rate (0: as fast as taken); lossless: batch, no frame dropped, references in line; "
           "covariance_scale, rest_density_fraction: the motion filter's weight on each frame and its rest model's walk; "
           "reference_pull: each frame's joints freed "
           "of the pull of the reference it was mapped against, measured on the twin in the first seconds.")
      .def(
          "start",
          [](PyLiveEngine& p, const std::optional<std::string>& source) {
            py::gil_scoped_release release;
            if (source) p.engine->start(*source);
            else p.engine->start();
          },
          py::arg("source") = py::none(),
          "Follows a source: a device number, /dev/videoN, a video file, an image folder or file, or a GStreamer "
          "pipeline. ValueError when it cannot be opened. Without a source, frames come from push().")
      .def(
          "push",
          [](PyLiveEngine& p, const py::array& frame, const std::string& name, int index, double time_s) {
            GrayImage gray = to_gray(frame);
            py::gil_scoped_release release;
            p.engine->push(std::move(gray), name, index, time_s);
          },
          py::arg("frame"), py::arg("name") = "", py::arg("index") = -1, py::arg("time_s") = -1.0,
          "A frame that arrived now (2-D uint8, uint16 or float32); time_s: when it was taken on the recording's "
          "clock (the motion filter's time), default its arrival.")
      .def(
          "register_at",
          [](PyLiveEngine& p, const JointValues& known, int frames) {
            const Configuration q = configuration(p.engine->kinematics(), known);
            p.engine->register_at(q, frames);
          },
          py::arg("known"), py::arg("frames") = 20,
          "The set-up stands at `known` ({joint: value}, home for joints not named) for the next `frames` mapped "
          "frames: they register the camera (its pose corrected so the twin maps them at `known`), and later "
          "frames are mapped with it; stats() says when it is done and the correction. ValueError out of range.")
      .def("stop", [](PyLiveEngine& p) {
        py::gil_scoped_release release;
        p.engine->stop();
      })
      .def(
          "wait",
          [](PyLiveEngine& p, double timeout_s) {
            py::gil_scoped_release release;
            return p.engine->wait_until_done(timeout_s);
          },
          py::arg("timeout_s"), "Until the source has ended and its frames are mapped; False on timeout.")
      .def_property_readonly("running", [](const PyLiveEngine& p) { return p.engine->running(); })
      .def_property_readonly("solved_joints", [](const PyLiveEngine& p) { return p.engine->solved_joints(); })
      .def_property_readonly("joints", [](const PyLiveEngine& p) {
        return named(p.engine->kinematics(), p.engine->configuration());
      }, "What the twin shows now (every joint).")
      .def(
          "latest",
          [](const PyLiveEngine& p, std::uint64_t after) -> py::object {
            const auto r = p.engine->latest(after);
            if (!r) return py::none();
            return live_dict(*p.engine, *r);
          },
          py::arg("after") = 0, "The newest result with a sequence number above `after`, or None.")
      .def(
          "drain",
          [](PyLiveEngine& p) {
            py::list out;
            for (const live::LiveResult& r : p.engine->drain()) out.append(live_dict(*p.engine, r));
            return out;
          },
          "Every result since the last drain, oldest first (for recording and track.csv).")
      .def("stats", [](const PyLiveEngine& p) { return stats_dict(p.engine->stats()); })
      .def(
          "latest_frame",
          [](const PyLiveEngine& p) -> py::object {
            const GrayImage g = p.engine->latest_frame();
            if (g.empty()) return py::none();
            py::array_t<std::uint8_t> out({g.height(), g.width()});
            auto v = out.mutable_unchecked<2>();
            for (int y = 0; y < g.height(); ++y)
              for (int x = 0; x < g.width(); ++x)
                v(y, x) = static_cast<std::uint8_t>(std::clamp(g.at(x, y) + 0.5f, 0.0f, 255.0f));
            return out;
          },
          "The newest frame mapped, as 8-bit grey (None before any).");
}

}  // namespace semtwin::python
