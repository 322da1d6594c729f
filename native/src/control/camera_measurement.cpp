#include "control/camera_measurement.hpp"

#include <cmath>

#include "core/error.hpp"
#include "live/joint_covariance.hpp"

namespace semtwin::control {

namespace {

geometry::Camera camera_of(const Setup& setup) {
  const auto& d = setup.camera.distortion;
  return geometry::Camera::from_matrix(setup.camera.K(), geometry::Distortion{d[0], d[1], d[2], d[3], d[4]});
}

mapping::ReferenceMap reference_at(const render::IrRenderer& renderer, const KinematicTree& tree,
                                   const mapping::MarkerModel& marker, const geometry::Camera& camera,
                                   const Configuration& q, double hessian_threshold) {
  const render::IrRender view = renderer.render_marker_box(q);
  const Eigen::Isometry3d camera_from_marker = tree.camera_from_frame("marker", q);
  mapping::ReferenceMapOptions o;
  o.surf.hessian_threshold = hessian_threshold;
  return mapping::build_reference_map(view.image, view.marker_mask, marker, camera,
                                      geometry::Pose{camera_from_marker.linear(), camera_from_marker.translation()}, o);
}

}  // namespace

CameraMeasurement::CameraMeasurement(const Setup& setup, FrameGrabber& grabber, const Configuration& start,
                                     const MeasurementOptions& options)
    : setup_(setup),
      tree_(setup_),
      grabber_(grabber),
      options_(options),
      renderer_(setup_, options.renderer),
      marker_(mapping::MarkerModel::from_setup(setup_)),
      camera_(camera_of(setup_)),
      average_([&] {
        StaticFrameAverageOptions o;
        o.max_frames = 64;
        o.response = setup.camera.response;
        return o;
      }()) {
  if (options.register_frames < 1) throw InvalidInput("CameraMeasurement: register_frames must be at least 1");
  reference_q_ = tree_.validated(start);
  mapper_ = std::make_unique<mapping::FrameMapper>(
      setup_, reference_at(renderer_, tree_, marker_, camera_, reference_q_, options_.reference_hessian_threshold),
      reference_q_, options_.mapper);
  for (const std::string& j : tree_.joints_moving("marker")) measured_.push_back(tree_.joint_index(j));
  offset_ = Eigen::VectorXd::Zero(tree_.dof());
  if (options.register_at_start) {
    const Measurement m = settled(options.register_frames);
    if (m.status == mapping::FrameStatus::lost)
      throw Error("CameraMeasurement: the camera does not see the marker at the start (" + m.message +
                  "): nothing to register on");
    for (int i : measured_) {
      double d = m.joints[i] - reference_q_[i];
      if (tree_.joint(i).wraps) d = std::remainder(d, 360.0);
      offset_[i] = d;
    }
    // Every later still is mapped with the response the registration's was: else the exponent
    // learnt from single frames while moving puts them 30-90 um deeper than the registration.
    mapper_->hold_response(true);
  }
}

void CameraMeasurement::set_reference(const Configuration& q) {
  reference_q_ = tree_.validated(q);
  mapper_->set_reference(reference_at(renderer_, tree_, marker_, camera_, reference_q_, options_.reference_hessian_threshold));
}

void CameraMeasurement::reacquire_at(const Configuration& q) {
  Configuration raw = tree_.validated(q);
  for (int i : measured_) raw[i] += offset_[i];
  mapper_->reset(tree_.wrapped(raw));
}

Measurement CameraMeasurement::from_result(const mapping::FrameResult& r, int frames) const {
  Measurement m;
  m.status = r.status;
  m.message = r.message;
  m.frames = frames;
  m.reprojection_px = r.reprojection_px;
  m.inliers = r.inliers;
  m.joints = r.joints;
  for (int i : measured_) m.joints[i] -= offset_[i];
  m.joints = tree_.wrapped(m.joints);
  return m;
}

void CameraMeasurement::add_precision(const mapping::FrameResult& r, Measurement* m) const {
  if (r.status == mapping::FrameStatus::lost || !(r.camera_from_marker.t.norm() > 0)) return;
  Eigen::Matrix<double, 6, 1> deeper = Eigen::Matrix<double, 6, 1>::Zero();
  deeper.tail<3>() = r.camera_from_marker.t.normalized();  // 1 mm along the line of sight
  const auto noise = live::joint_covariance(tree_, r.joints, "marker", measured_, r.covariance);
  const auto g = live::joint_change(tree_, r.joints, "marker", measured_, deeper);
  if (!noise || !g) return;
  m->covariance = *noise;
  m->depth_direction = *g;
}

Measurement CameraMeasurement::watch() {
  const GrayImage frame = grabber_.next_frame();
  ++frames_;
  average_.reset();
  return from_result(mapper_->process(frame), 1);
}

Measurement CameraMeasurement::settled(int frames, const std::atomic<bool>* abort) {
  if (frames < 1) throw InvalidInput("CameraMeasurement::settled: expected at least one frame");
  average_.reset();
  const GrayImage* mean = nullptr;
  for (int k = 0; k < frames; ++k) {
    if (abort && *abort) {
      Measurement m;
      m.message = "interrupted";
      m.frames = k;
      return m;
    }
    mean = &average_.push(grabber_.next_frame());
    ++frames_;
  }
  const mapping::FrameResult r = mapper_->process(*mean);
  Measurement m = from_result(r, frames);
  m.averaged = average_.count();
  add_precision(r, &m);
  return m;
}

}  // namespace semtwin::control
