#include "mapping/frame_mapper.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/error.hpp"
#include "kinematics/inverse_kinematics.hpp"
#include "mapping/corner_refinement.hpp"
#include "mapping/frame_confidence.hpp"
#include "mapping/frame_prediction.hpp"

namespace semtwin::mapping {

namespace {

Eigen::Isometry3d isometry_of(const geometry::Pose& p) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = p.R;
  t.translation() = p.t;
  return t;
}

std::string fmt(double v, int precision = 3) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(precision);
  s << v;
  return s.str();
}

geometry::Camera camera_of(const Setup& setup) {
  const auto& d = setup.camera.distortion;
  return geometry::Camera::from_matrix(setup.camera.K(), geometry::Distortion{d[0], d[1], d[2], d[3], d[4]});
}

// Every correspondence considered, with the stage that dropped it: the debugging images' data.
void record_correspondences(FrameResult& r, const std::vector<Correspondence>& list, const SurfFeatures& frame) {
  r.frame_px.resize(2, list.size());
  r.marker_xyz.resize(3, list.size());
  for (std::size_t i = 0; i < list.size(); ++i) {
    const Feature& f = frame.features[list[i].feature];
    r.frame_px.col(i) = Eigen::Vector2d(f.x, f.y);
    r.marker_xyz.col(i) = list[i].marker_xyz;
    r.plane.push_back(list[i].plane);
    r.source.push_back(static_cast<int>(list[i].source));
    r.dropped_at.push_back(static_cast<int>(list[i].dropped));
  }
}

}  // namespace

const char* to_string(FrameStatus status) {
  switch (status) {
    case FrameStatus::tracked: return "tracked";
    case FrameStatus::low_confidence: return "low_confidence";
    case FrameStatus::lost: return "lost";
  }
  return "?";
}

FrameMapper::FrameMapper(const Setup& setup, ReferenceMap map, const Configuration& map_joints,
                         const MapperOptions& options)
    : tree_(setup),
      camera_(camera_of(setup)),
      width_(setup.camera.width),
      height_(setup.camera.height),
      marker_(MarkerModel::from_setup(setup)),
      map_(std::move(map)),
      options_(options),
      solved_(tree_.joints_moving("marker")) {
  options_.photometric_alignment.frame_response = setup.camera.response;
  if (solved_.empty()) throw InvalidInput("no movable joint carries the marker: there is nothing to map");
  reset(map_joints);
}

void FrameMapper::set_reference(ReferenceMap map) { map_ = std::move(map); }

void FrameMapper::reset(const Configuration& joints) {
  state_ = {};
  state_.joints = tree_.validated(joints);
  state_.pose = kinematic_pose(state_.joints);  // the first frame is expected near the start, loosely
  state_.radius_px = options_.acquire_radius_px;
}

void FrameMapper::move_camera(const Setup& registered, const Configuration& known) {
  KinematicTree tree(registered);
  const Configuration q = tree.validated(known);
  tree_ = std::move(tree);
  camera_ = camera_of(registered);
  state_.joints = q;
  state_.jump.reset();
}

geometry::Pose FrameMapper::kinematic_pose(const Configuration& q) const {
  const Eigen::Isometry3d t = tree_.camera_from_frame("marker", q);
  return {t.linear(), t.translation()};
}

// The paper's pipeline, one frame: predict, detect, match, filter, pose, refine (corners, then
// photometric), joints, gate, judge. A stage that fails loses the frame and leaves the last good
// configuration as it was.
FrameResult FrameMapper::process(const GrayImage& frame) {
  FrameResult r;
  r.joints = r.measured_joints = state_.joints;
  if (frame.width() != width_ || frame.height() != height_)
    return lose(r, "the frame is " + std::to_string(frame.width()) + "x" + std::to_string(frame.height()) +
                       " px; the camera gives " + std::to_string(width_) + "x" + std::to_string(height_));

  const Prediction predicted = predict(r);  // where to look: near the last good pose, else everywhere
  const SurfFeatures current = detect(frame, r.roi, predicted.map_px, predicted.previous_px);
  r.features = static_cast<int>(current.features.size());
  if (r.features < 4) return lose(r, "no features where the marker should be (" + std::to_string(r.features) + " found)");

  // Correspondences: real-to-virtual from the map, and t -> t+1 from the last good frame.
  Correspondences c = merge_matches(current, map_, match(current, map_.features, predicted.map_px), state_.previous,
                                    predicted.to_previous
                                        ? match(current, state_.previous.features, predicted.previous_px)
                                        : std::vector<Match>{});
  r.matches = static_cast<int>(c.list.size());
  if (r.matches < options_.min_matches)
    return lose(r, "only " + std::to_string(r.matches) + " features match the marker (is it in view?)");

  // The paper's filters: static background, outside the marker, off its planes' homographies.
  drop_static_points(c, options_.static_px, options_.moving_px);
  drop_outside_outline(c.list, current.features, r.roi.empty() ? std::vector<Eigen::Vector2d>{} : r.predicted_outline,
                       state_.radius_px);
  const std::vector<int> best_plane = drop_off_plane(c.list, current.features, marker_, camera_,
                                                     options_.homography_threshold_px, options_.min_plane_points);
  const std::vector<int> survivors = kept(c.list);
  if (static_cast<int>(survivors.size()) < options_.min_inliers) {
    record_correspondences(r, c.list, current);
    return lose(r, "only " + std::to_string(survivors.size()) + " correspondences survive the filters");
  }

  // Pose: from the features, then the marker's corners, then its every textured pixel.
  const MarkerPose pose = estimate_marker_pose(c.list, current.features, survivors, best_plane, camera_, state_.pose,
                                               options_.inlier_threshold_px, options_.min_inliers);
  record_correspondences(r, c.list, current);
  if (!pose.ok) return lose(r, pose.message);
  r.inliers = static_cast<int>(pose.inliers.size());
  const Refined refined = refine(frame, pose, r);

  // Joints, through the camera's pose in the chamber and the inverse kinematics.
  const InverseKinematicsResult ik = solve_joints(refined.pose.pose);
  r.ik_error_mm = ik.position_error_mm;
  r.ik_error_deg = ik.rotation_error_deg;
  if (ik.position_error_mm > options_.max_ik_error_mm)
    return lose(r, "the measured marker pose is " + fmt(ik.position_error_mm) + " mm from any the stage can reach");
  const JumpGate::Verdict jump = state_.jump.check(
      tree_.chamber_from_frame("marker", state_.joints), tree_.chamber_from_frame("marker", ik.q), state_.measured,
      {options_.max_jump_mm, options_.max_jump_deg, options_.jump_confirmations});
  if (!jump.accepted) {  // lost for now, but not a loss: the search stays where it was
    r.status = FrameStatus::lost;
    r.message = "sudden jump of " + fmt(jump.jump_mm) + " mm, " + fmt(jump.jump_deg, 2) +
                " deg from the last good frame: waiting for the next frames to confirm it";
    return r;
  }

  r.measured_joints = ik.q;
  r.joints = tree_.quantised(ik.q);
  r.camera_from_marker_kinematic = kinematic_pose(ik.q);
  r.reprojection_px = kinematic_reprojection_px(ik.q, refined.support);  // the paper's figure of merit
  judge(r, ik);
  keep(r, refined.pose.pose, current, c.list, pose.inliers);
  return r;
}

FrameMapper::Prediction FrameMapper::predict(FrameResult& r) const {
  Prediction p;
  p.to_previous = options_.frame_to_frame && !state_.previous.points.empty();
  if (!state_.pose) return p;
  r.predicted_outline = predicted_outline(marker_, camera_, *state_.pose);
  r.roi = search_region(r.predicted_outline, options_.roi_margin_px + state_.radius_px, width_, height_);
  p.map_px = predicted_pixels(map_.points, camera_, *state_.pose);
  if (p.to_previous) p.previous_px = predicted_pixels(state_.previous.points, camera_, *state_.pose);
  return p;
}

// The features' pose refined on the marker's corners, then on its textured pixels.
FrameMapper::Refined FrameMapper::refine(const GrayImage& frame, const MarkerPose& pose, FrameResult& r) const {
  const CornerRefinement fine = refine_on_corners(
      map_, frame, marker_, camera_, pose.refined,
      {options_.corner_passes, options_.min_corners, options_.corner_inlier_px, options_.corner_alignment});
  Refined out{fine.refined, fine.corners > 0 ? fine.points : pose.points};
  r.corners = fine.corners;
  r.corner_xyz = fine.points.object;
  r.corner_px = fine.points.image;
  r.camera_from_marker = out.pose.pose;
  r.pose_rms_px = out.pose.rms_px;
  r.covariance = out.pose.covariance;
  align_photometrically(frame, out.support, out.pose, r);
  return out;
}

// Off the steps: they are snapped afterwards, so that the result keeps both.
InverseKinematicsResult FrameMapper::solve_joints(const geometry::Pose& camera_from_marker) const {
  const Eigen::Isometry3d chamber_from_marker = tree_.chamber_from_camera(state_.joints) * isometry_of(camera_from_marker);
  InverseKinematicsOptions options;
  options.length_scale_mm = options_.ik_length_scale_mm;
  options.quantise = false;
  return solve_inverse_kinematics(tree_, "marker", chamber_from_marker, solved_, state_.joints, options);
}

// Tracked, or low-confidence with the doubts as its message.
void FrameMapper::judge(FrameResult& r, const InverseKinematicsResult& ik) const {
  const std::vector<std::string> doubts = confidence_doubts(
      {r.inliers, r.pose_rms_px, std::sqrt(r.covariance.diagonal().tail<3>().maxCoeff()), ik.position_error_mm,
       ik.at_limit, r.surface_pixels > 0},
      {options_.confident_inliers, options_.confident_rms_px, options_.confident_sigma_mm,
       options_.confident_ik_error_mm});
  r.status = doubts.empty() ? FrameStatus::tracked : FrameStatus::low_confidence;
  for (std::size_t i = 0; i < doubts.size(); ++i) r.message += (i ? ", " : "") + doubts[i];
}

// A mapped frame's state: its joints, its pose for the next prediction, its inliers for t -> t+1.
void FrameMapper::keep(const FrameResult& r, const geometry::Pose& camera_from_marker, const SurfFeatures& frame,
                       const std::vector<Correspondence>& list, const std::vector<int>& inliers) {
  State& s = state_;
  s.joints = r.joints;
  s.pose = camera_from_marker;
  s.radius_px = options_.guided.radius_px;
  s.lost_streak = 0;
  s.measured = true;
  if (r.surface_pixels > 0) s.blur_px = r.frame_blur_px, s.blur_anisotropy_px2 = r.frame_blur_anisotropy_px2;
  if (r.surface_pixels > 0 && r.response_fitted) {
    // A running mean over the first fits, then a moving one (the camera may warm up).
    const double share = std::max(options_.response_learning, 1.0 / (response_.fits + 1));
    response_.exponent += share * (r.frame_response_exponent - response_.exponent);
    ++response_.fits;
    response_.since_fit = 0;
  } else if (r.surface_pixels > 0) {
    ++response_.since_fit;
  }
  TrackedFeatures& p = s.previous;
  p = {};
  p.features.descriptors.resize(static_cast<Eigen::Index>(inliers.size()), frame.descriptors.cols());
  for (std::size_t k = 0; k < inliers.size(); ++k) {
    const Correspondence& c = list[inliers[k]];
    p.features.features.push_back(frame.features[c.feature]);
    p.features.descriptors.row(static_cast<Eigen::Index>(k)) = frame.descriptors.row(c.feature);
    p.points.push_back({c.marker_xyz, c.plane});
  }
}

SurfFeatures FrameMapper::detect(const GrayImage& frame, const Region& roi, const Eigen::Matrix2Xd& map_predicted,
                                 const Eigen::Matrix2Xd& previous_predicted) const {
  SurfOptions surf = options_.surf;
  surf.roi = roi;
  if (!state_.pose) return detect_and_describe(frame, surf);
  // Guided matching pairs a feature only with points predicted within the radius: a feature near
  // none of them, about three in four of the region's, needs no orientation or descriptor.
  const double radius = state_.radius_px;
  return detect_and_describe_where(frame, surf, [&](const Feature& f) {
    return near_any(map_predicted, f, radius) || near_any(previous_predicted, f, radius);
  });
}

std::vector<Match> FrameMapper::match(const SurfFeatures& frame, const SurfFeatures& known,
                                      const Eigen::Matrix2Xd& predicted) const {
  if (!state_.pose) return match_descriptors(frame, known, options_.match);
  GuidedMatchOptions guide = options_.guided;
  guide.radius_px = state_.radius_px;
  return match_guided(frame, known, predicted, guide);
}

// The marker's every textured pixel aligned on linear radiance: the final pose when it settles.
void FrameMapper::align_photometrically(const GrayImage& frame, const PosePoints& support,
                                        geometry::RefinedPose& refined, FrameResult& r) const {
  if (!options_.photometric || map_.surface.empty()) return;
  PhotometricOptions photometric = options_.photometric_alignment;
  if (state_.blur_px >= 0) {
    photometric.initial_blur_px = state_.blur_px;
    photometric.initial_anisotropy_px2 = state_.blur_anisotropy_px2;
  }
  photometric.initial_response_exponent = response_.exponent;
  photometric.response_exponent = photometric.response_exponent && !response_.held &&
                                  (response_.fits < options_.response_learning_frames ||
                                   response_.since_fit + 1 >= options_.response_refit_every);
  PhotometricAlignment dense = align_marker_surface(map_.surface, frame, camera_, refined.pose, photometric);
  if (photometric.response_exponent &&
      (!dense.ok || std::abs(dense.response_exponent - response_.exponent) > options_.response_stray)) {
    photometric.response_exponent = false;  // aligned again with the camera's curve held
    dense = align_marker_surface(map_.surface, frame, camera_, refined.pose, photometric);
  }
  if (!dense.ok) {
    r.photometric_message = dense.message;
    return;
  }
  r.frame_response_exponent = dense.response_exponent;
  r.response_fitted = photometric.response_exponent;
  r.camera_from_marker = refined.pose = dense.pose;
  r.covariance = dense.covariance;
  r.surface_pixels = dense.pixels;
  r.photometric_rms = dense.rms;
  r.frame_blur_px = dense.blur_px;
  r.frame_blur_anisotropy_px2 = dense.anisotropy_px2;
  Eigen::Matrix2Xd ideal(2, support.image.cols());
  for (Eigen::Index k = 0; k < ideal.cols(); ++k) ideal.col(k) = camera_.ideal_pixel(support.image.col(k));
  r.pose_rms_px =
      std::sqrt(geometry::detail::residuals(support.object, ideal, camera_, dense.pose).colwise().squaredNorm().mean());
}

// The mean distance between where the frame shows the support points and where the joints'
// configuration puts them.
double FrameMapper::kinematic_reprojection_px(const Configuration& q, const PosePoints& support) const {
  const geometry::Pose camera_from_marker = kinematic_pose(q);
  double sum = 0;
  for (Eigen::Index k = 0; k < support.object.cols(); ++k) {
    const Eigen::Vector3d c = camera_from_marker * Eigen::Vector3d(support.object.col(k));
    sum += (camera_.pixel(Eigen::Vector2d(c.x() / c.z(), c.y() / c.z())) - camera_.ideal_pixel(support.image.col(k))).norm();
  }
  return sum / std::max<Eigen::Index>(1, support.object.cols());
}

// A lost frame: look for the next one loosely around the last good configuration, then, after
// global_after_lost losses in a row, everywhere.
FrameResult FrameMapper::lose(FrameResult& r, std::string why) {
  r.status = FrameStatus::lost;
  r.message = std::move(why);
  r.joints = r.measured_joints = state_.joints;
  ++state_.lost_streak;
  state_.radius_px = options_.acquire_radius_px;
  if (state_.lost_streak >= options_.global_after_lost) state_.pose.reset();
  else state_.pose = kinematic_pose(state_.joints);
  state_.previous = {};
  return r;
}

}  // namespace semtwin::mapping
