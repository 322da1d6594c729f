// The controller's eyes: camera frames mapped by the twin's mapping stack (FrameMapper against a
// reference rendered natively by the twin), exactly the path a real station's frames take. It
// never sees the plant's truth.
//
//   CameraMeasurement eyes(setup, grabber, start);  // reference at the start; registered there
//   Measurement m = eyes.watch();                   // one frame, while moving: is it still tracked?
//   Measurement s = eyes.settled(8);                // 8 still frames averaged, then mapped
#pragma once

#include <atomic>
#include <memory>
#include <string>
#include <vector>

#include "control/simulated_camera.hpp"
#include "image/static_frame_average.hpp"
#include "mapping/frame_mapper.hpp"
#include "render/ir_renderer.hpp"

namespace semtwin::control {

struct MeasurementOptions {
  mapping::MapperOptions mapper;
  render::IrRenderOptions renderer;          // the references'
  double reference_hessian_threshold = mapping::kSmallMarkerHessianThreshold;  // as the live engine's
  // The start is a known configuration (the controller is told where it begins): the mapping's
  // offset there (what the frames' camera does that the twin's renders do not) is taken out of
  // every later measurement, as `semtwin map --register` does for a batch.
  bool register_at_start = true;
  int register_frames = 16;
};

struct Measurement {
  mapping::FrameStatus status = mapping::FrameStatus::lost;
  std::string message;
  Configuration joints;  // registered; the mapper's last good configuration when lost
  int frames = 0;        // camera frames it took
  int averaged = 1;      // of which in the still average (it restarts when the scene changes)
  double reprojection_px = 0;
  int inliers = 0;
  // Of joints[measured_joints()], in that order: the pose's covariance from the mapping through
  // the inverse kinematics (its noise), and the joints' change for 1 mm more depth of the marker
  // along the line of sight (the direction of the mapping's bias, which still frames do not
  // average out). Both empty when lost or unknown, and on frames while moving (watch()).
  Eigen::MatrixXd covariance;
  Eigen::VectorXd depth_direction;
};

class CameraMeasurement {
 public:
  // Renders the first reference at `start` and, when registering, maps still frames there.
  CameraMeasurement(const Setup& setup, FrameGrabber& grabber, const Configuration& start,
                    const MeasurementOptions& options = {});

  Measurement watch();
  // Stops early (lost, "interrupted") once *abort turns true.
  Measurement settled(int frames, const std::atomic<bool>* abort = nullptr);
  // A new reference rendered at q (the twin where the stage is about to be).
  void set_reference(const Configuration& q);
  // The mapping's tracking started again at q (as measured: the registration's offsets are
  // added back): its prediction, search region and jump gate forget the frames before.
  void reacquire_at(const Configuration& q);
  const Configuration& reference_configuration() const { return reference_q_; }
  // Configuration indices of the joints the camera measures (those that carry the marker).
  const std::vector<int>& measured_joints() const { return measured_; }
  const Eigen::VectorXd& registration_offset() const { return offset_; }
  // The camera's response exponent the frames are mapped with (held from the registration on).
  double response_exponent() const { return mapper_->response_exponent(); }
  int frames() const { return frames_; }
  double frame_period_s() const { return grabber_.frame_period_s(); }

 private:
  Measurement from_result(const mapping::FrameResult& r, int frames) const;
  // A measurement at rest's covariance and depth direction (below), from the mapping's pose
  // covariance; left empty when lost. Not for frames while moving: nothing weighs those.
  void add_precision(const mapping::FrameResult& r, Measurement* m) const;

  Setup setup_;
  KinematicTree tree_;
  FrameGrabber& grabber_;
  MeasurementOptions options_;
  render::IrRenderer renderer_;
  mapping::MarkerModel marker_;
  geometry::Camera camera_;
  std::unique_ptr<mapping::FrameMapper> mapper_;
  StaticFrameAverage average_;
  Configuration reference_q_;
  std::vector<int> measured_;
  Eigen::VectorXd offset_;  // over the whole configuration, zero off the measured joints
  int frames_ = 0;
};

}  // namespace semtwin::control
