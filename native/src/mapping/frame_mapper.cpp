#include "mapping/frame_mapper.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>

#include <opencv2/imgproc.hpp>

#include "core/error.hpp"
#include "geometry/refine_pose.hpp"
#include "geometry/robust_homography.hpp"
#include "kinematics/inverse_kinematics.hpp"

namespace semtwin::mapping {

namespace {

enum Dropped { kept = 0, static_point = 1, outside_marker = 2, off_plane = 3, reprojection = 4 };

geometry::Pose pose_of(const Eigen::Isometry3d& t) { return {t.linear(), t.translation()}; }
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

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

geometry::Camera camera_of(const Setup& setup) {
  const auto& d = setup.camera.distortion;
  return geometry::Camera::from_matrix(setup.camera.K(), geometry::Distortion{d[0], d[1], d[2], d[3], d[4]});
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
  joints_ = tree_.validated(joints);
  pose_ = kinematic_pose(joints_);  // the first frame is expected near the start, loosely
  radius_px_ = options_.acquire_radius_px;
  lost_streak_ = 0;
  previous_ = {};
  measured_ = false;
  jump_candidate_.reset();
  jump_votes_ = 0;
  blur_px_ = -1;
  blur_anisotropy_px2_ = 0;
}

geometry::Pose FrameMapper::kinematic_pose(const Configuration& q) const {
  return pose_of(tree_.chamber_from_camera(q).inverse() * tree_.chamber_from_frame("marker", q));
}

FrameMapper::State FrameMapper::state() const {
  return {joints_, pose_, radius_px_, lost_streak_, previous_, measured_, jump_candidate_, jump_votes_,
          blur_px_, blur_anisotropy_px2_, response_exponent_};
}

void FrameMapper::restore(const State& s) {
  joints_ = s.joints;
  pose_ = s.pose;
  radius_px_ = s.radius_px;
  lost_streak_ = s.lost_streak;
  previous_ = s.previous;
  measured_ = s.measured;
  jump_candidate_ = s.jump_candidate;
  jump_votes_ = s.jump_votes;
  blur_px_ = s.blur_px;
  blur_anisotropy_px2_ = s.blur_anisotropy_px2;
  response_exponent_ = s.response_exponent;
}

std::vector<Eigen::Vector2d> FrameMapper::predicted_outline() const {
  std::vector<cv::Point2f> projected;
  for (const Eigen::Vector3d& corner : marker_.corners()) {
    const Eigen::Vector3d c = *pose_ * corner;
    if (c.z() <= 0) return {};
    const Eigen::Vector2d px = camera_.pixel(Eigen::Vector2d(c.x() / c.z(), c.y() / c.z()));
    projected.emplace_back(float(px.x()), float(px.y()));
  }
  std::vector<cv::Point2f> hull;
  cv::convexHull(projected, hull);
  std::vector<Eigen::Vector2d> out;
  for (const cv::Point2f& p : hull) out.emplace_back(p.x, p.y);
  return out;
}

FrameResult FrameMapper::process(const GrayImage& frame) {
  FrameResult r;
  r.joints = joints_;
  auto lost = [&](std::string why) {
    r.status = FrameStatus::lost;
    r.message = std::move(why);
    r.joints = joints_;
    // Look for the next frame loosely around the last good configuration, then everywhere.
    ++lost_streak_;
    radius_px_ = options_.acquire_radius_px;
    if (lost_streak_ >= options_.global_after_lost) pose_.reset();
    else pose_ = kinematic_pose(joints_);
    previous_ = {};
    return r;
  };
  if (frame.width() != width_ || frame.height() != height_)
    return lost("the frame is " + std::to_string(frame.width()) + "x" + std::to_string(frame.height()) +
                " px; the camera gives " + std::to_string(width_) + "x" + std::to_string(height_));

  // Where to look: around the marker as the last good pose predicts it, else everywhere.
  SurfOptions surf = options_.surf;
  surf.roi = {};
  if (pose_) r.predicted_outline = predicted_outline();
  std::vector<cv::Point2f> outline;
  if (!r.predicted_outline.empty()) {
    double x0 = 1e18, y0 = 1e18, x1 = -1e18, y1 = -1e18;
    for (const Eigen::Vector2d& p : r.predicted_outline) {
      outline.emplace_back(float(p.x()), float(p.y()));
      x0 = std::min(x0, p.x()), y0 = std::min(y0, p.y()), x1 = std::max(x1, p.x()), y1 = std::max(y1, p.y());
    }
    const double m = options_.roi_margin_px + radius_px_;
    const int rx0 = std::clamp(int(std::floor(x0 - m)), 0, width_), ry0 = std::clamp(int(std::floor(y0 - m)), 0, height_);
    const int rx1 = std::clamp(int(std::ceil(x1 + m)), 0, width_), ry1 = std::clamp(int(std::ceil(y1 + m)), 0, height_);
    if (rx1 - rx0 >= 32 && ry1 - ry0 >= 32) surf.roi = {rx0, ry0, rx1 - rx0, ry1 - ry0};
    else outline.clear();  // the prediction leaves the image: search it all
  }
  r.roi = surf.roi;

  // Where the prediction puts each known point, for guided matching.
  auto predictions = [&](const std::vector<MapPoint>& points) {
    Eigen::Matrix2Xd px(2, points.size());
    for (std::size_t i = 0; i < points.size(); ++i) {
      const Eigen::Vector3d c = *pose_ * points[i].marker_xyz;
      px.col(i) = c.z() > 0 ? camera_.pixel(Eigen::Vector2d(c.x() / c.z(), c.y() / c.z()))
                            : Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
    }
    return px;
  };
  GuidedMatchOptions guide = options_.guided;
  guide.radius_px = radius_px_;
  const bool to_previous = options_.frame_to_frame && !previous_.points.empty();
  Eigen::Matrix2Xd map_predicted, previous_predicted;
  SurfFeatures current;
  if (pose_) {
    // Guided matching pairs a feature only with points predicted within the radius (the test
    // below is match_guided's): a feature near none of them, about three in four of the region's,
    // needs no orientation or descriptor.
    map_predicted = predictions(map_.points);
    if (to_previous) previous_predicted = predictions(previous_.points);
    const double r2 = guide.radius_px * guide.radius_px;
    auto near_any = [&](const Eigen::Matrix2Xd& px, const Feature& f) {
      for (Eigen::Index k = 0; k < px.cols(); ++k) {
        const double dx = f.x - px(0, k), dy = f.y - px(1, k);
        if (dx * dx + dy * dy <= r2) return true;
      }
      return false;
    };
    current = detect_and_describe_where(
        frame, surf, [&](const Feature& f) { return near_any(map_predicted, f) || near_any(previous_predicted, f); });
  } else {
    current = detect_and_describe(frame, surf);
  }
  r.features = static_cast<int>(current.features.size());
  if (r.features < 4) return lost("no features where the marker should be (" + std::to_string(r.features) + " found)");

  // Correspondences: real-to-virtual from the map, and t -> t+1 from the last good frame.
  struct Candidate {
    int feature;
    Eigen::Vector3d xyz;
    int plane, source, dropped;
  };
  std::vector<Candidate> candidates;
  std::vector<int> candidate_of(current.features.size(), -1);
  auto match_to = [&](const SurfFeatures& known, const Eigen::Matrix2Xd& predicted) {
    return pose_ ? match_guided(current, known, predicted, guide) : match_descriptors(current, known, options_.match);
  };
  for (const Match& m : match_to(map_.features, map_predicted)) {
    candidate_of[m.query] = static_cast<int>(candidates.size());
    candidates.push_back({m.query, map_.points[m.train].marker_xyz, map_.points[m.train].plane, 0, kept});
  }
  std::vector<double> moved(current.features.size(), std::numeric_limits<double>::quiet_NaN());
  if (to_previous) {
    for (const Match& m : match_to(previous_.features, previous_predicted)) {
      const Feature& a = current.features[m.query];
      const Feature& b = previous_.features.features[m.train];
      moved[m.query] = std::hypot(a.x - b.x, a.y - b.y);
      if (candidate_of[m.query] >= 0) continue;  // the map's 3D position is exact: keep it
      // A point the map already gave another feature of this frame: one of the two is a wrong
      // match, and the pose would see one physical point twice.
      const Eigen::Vector3d& xyz = previous_.points[m.train].marker_xyz;
      if (std::any_of(candidates.begin(), candidates.end(), [&](const Candidate& c) { return c.xyz == xyz; }))
        continue;
      candidate_of[m.query] = static_cast<int>(candidates.size());
      candidates.push_back({m.query, xyz, previous_.points[m.train].plane, 1, kept});
    }
  }
  r.matches = static_cast<int>(candidates.size());
  if (r.matches < options_.min_matches)
    return lost("only " + std::to_string(r.matches) + " features match the marker (is it in view?)");

  // Filter 1: points that stay put while the marker moves belong to the chamber's background.
  std::vector<double> displacements;
  for (const Candidate& c : candidates)
    if (!std::isnan(moved[c.feature])) displacements.push_back(moved[c.feature]);
  if (median(displacements) > options_.moving_px)
    for (Candidate& c : candidates)
      if (!std::isnan(moved[c.feature]) && moved[c.feature] < options_.static_px) c.dropped = static_point;

  // Filter 2: outside the marker's predicted surface.
  if (!outline.empty())
    for (Candidate& c : candidates) {
      const Feature& f = current.features[c.feature];
      if (c.dropped == kept &&
          cv::pointPolygonTest(outline, cv::Point2f(float(f.x), float(f.y)), true) < -radius_px_)
        c.dropped = outside_marker;
    }

  // Filter 3: each of the marker's planes maps to the image by a homography; points off it go.
  std::map<int, std::vector<int>> by_plane;
  for (std::size_t i = 0; i < candidates.size(); ++i)
    if (candidates[i].dropped == kept) by_plane[candidates[i].plane].push_back(static_cast<int>(i));
  geometry::RobustHomographyOptions hopt;
  hopt.threshold_px = options_.homography_threshold_px;
  int largest_plane = -1;
  std::size_t largest = 0;
  for (auto& [plane, members] : by_plane) {
    if (static_cast<int>(members.size()) < options_.min_plane_points) continue;
    Eigen::Matrix2Xd src(2, members.size()), dst(2, members.size());
    for (std::size_t k = 0; k < members.size(); ++k) {
      const Candidate& c = candidates[members[k]];
      src.col(k) = marker_.in_plane(plane, c.xyz);
      dst.col(k) = camera_.ideal_pixel({current.features[c.feature].x, current.features[c.feature].y});
    }
    const geometry::RobustHomography h = geometry::find_homography(src, dst, hopt);
    std::vector<int> survivors;
    for (std::size_t k = 0; k < members.size(); ++k) {
      if (h.found && h.inliers[k]) survivors.push_back(members[k]);
      else candidates[members[k]].dropped = off_plane;
    }
    members = survivors;
    if (members.size() > largest) largest = members.size(), largest_plane = plane;
  }

  std::vector<int> alive;
  for (std::size_t i = 0; i < candidates.size(); ++i)
    if (candidates[i].dropped == kept) alive.push_back(static_cast<int>(i));
  auto record_debug = [&]() {
    r.frame_px.resize(2, candidates.size());
    r.marker_xyz.resize(3, candidates.size());
    for (std::size_t i = 0; i < candidates.size(); ++i) {
      const Feature& f = current.features[candidates[i].feature];
      r.frame_px.col(i) = Eigen::Vector2d(f.x, f.y);
      r.marker_xyz.col(i) = candidates[i].xyz;
      r.plane.push_back(candidates[i].plane);
      r.source.push_back(candidates[i].source);
      r.dropped_at.push_back(candidates[i].dropped);
    }
  };
  if (static_cast<int>(alive.size()) < options_.min_inliers) {
    record_debug();
    return lost("only " + std::to_string(alive.size()) + " correspondences survive the filters");
  }
  auto gather = [&](const std::vector<int>& idx, Eigen::Matrix3Xd& object, Eigen::Matrix2Xd& image) {
    object.resize(3, idx.size());
    image.resize(2, idx.size());
    for (std::size_t k = 0; k < idx.size(); ++k) {
      object.col(k) = candidates[idx[k]].xyz;
      const Feature& f = current.features[candidates[idx[k]].feature];
      image.col(k) = Eigen::Vector2d(f.x, f.y);
    }
  };

  // Pose: coplanar POSIT on the best-supported plane, then refinement on every marker plane.
  Eigen::Matrix3Xd object;
  Eigen::Matrix2Xd image;
  gather(largest >= 4 ? by_plane[largest_plane] : alive, object, image);
  geometry::EstimatePoseOptions popt;
  popt.max_rms_px = 1e9;  // judged below, on all planes
  const geometry::PoseEstimate first = geometry::estimate_pose(object, image, camera_, popt, pose_);
  if (first.status != geometry::PoseStatus::ok) {
    record_debug();
    return lost(std::string("no pose: ") + geometry::to_string(first.status) +
                (first.message.empty() ? "" : " (" + first.message + ")"));
  }
  geometry::RefinedPose refined;
  try {
    gather(alive, object, image);
    geometry::RefineOptions robust;
    robust.loss = geometry::Loss::huber;
    robust.loss_scale_px = options_.inlier_threshold_px / 2;
    refined = geometry::refine_pose(object, image, camera_, first.pose, robust);
    std::vector<int> inliers;
    for (std::size_t k = 0; k < alive.size(); ++k) {
      if (refined.errors_px[static_cast<Eigen::Index>(k)] < options_.inlier_threshold_px) inliers.push_back(alive[k]);
      else candidates[alive[k]].dropped = reprojection;
    }
    alive = inliers;
    record_debug();
    if (static_cast<int>(alive.size()) < options_.min_inliers)
      return lost("only " + std::to_string(alive.size()) + " points agree with the marker's pose");
    gather(alive, object, image);
    refined = geometry::refine_pose(object, image, camera_, refined.pose);
  } catch (const InvalidInput& e) {
    if (r.dropped_at.empty()) record_debug();
    return lost(std::string("pose refinement failed: ") + e.what());
  }
  r.inliers = static_cast<int>(alive.size());

  // The precise step: the marker's corners aligned between the reference render and the frame.
  if (options_.corner_passes > 0 && !map_.image.empty()) {
    const std::vector<Eigen::Vector3d> in_map = marker_.visible_corners(camera_, map_.camera_from_marker);
    for (int pass = 0; pass < options_.corner_passes; ++pass) {
      const std::vector<Eigen::Vector3d> now_seen = marker_.visible_corners(camera_, refined.pose);
      std::vector<Eigen::Vector3d> obj;
      std::vector<Eigen::Vector2d> img;
      for (const Eigen::Vector3d& c : now_seen) {
        if (std::none_of(in_map.begin(), in_map.end(), [&](const Eigen::Vector3d& m) { return (m - c).norm() < 1e-9; }))
          continue;
        auto project = [&](const geometry::Pose& p) {
          const Eigen::Vector3d x = p * c;
          return camera_.pixel(Eigen::Vector2d(x.x() / x.z(), x.y() / x.z()));
        };
        const PatchAlignment a = align_patch(map_.image, project(map_.camera_from_marker), frame,
                                             project(refined.pose), options_.corner_alignment);
        if (!a.ok) continue;
        obj.push_back(c);
        img.push_back(camera_.ideal_pixel(a.target_px));
      }
      if (static_cast<int>(obj.size()) < options_.min_corners) break;
      Eigen::Matrix3Xd co(3, obj.size());
      Eigen::Matrix2Xd ci(2, obj.size());
      for (std::size_t k = 0; k < obj.size(); ++k) co.col(k) = obj[k], ci.col(k) = img[k];
      try {
        geometry::RefineOptions robust;
        robust.loss = geometry::Loss::huber;
        robust.loss_scale_px = options_.corner_inlier_px / 2;
        const geometry::RefinedPose rough = geometry::refine_pose(co, ci, camera_, refined.pose, robust);
        std::vector<int> keep;
        for (Eigen::Index k = 0; k < co.cols(); ++k)
          if (rough.errors_px[k] < options_.corner_inlier_px) keep.push_back(int(k));
        if (static_cast<int>(keep.size()) < options_.min_corners) break;
        Eigen::Matrix3Xd ko(3, keep.size());
        Eigen::Matrix2Xd ki(2, keep.size());
        for (std::size_t k = 0; k < keep.size(); ++k) ko.col(k) = co.col(keep[k]), ki.col(k) = ci.col(keep[k]);
        refined = geometry::refine_pose(ko, ki, camera_, rough.pose);
        object = ko;
        image = ki;
        r.corners = static_cast<int>(keep.size());
        r.corner_xyz = ko;
        r.corner_px = ki;
      } catch (const InvalidInput&) {
        break;  // keep the feature-based pose
      }
    }
  }
  r.camera_from_marker = refined.pose;
  r.pose_rms_px = refined.rms_px;
  r.covariance = refined.covariance;
  if (options_.photometric && !map_.surface.empty()) {
    PhotometricOptions photometric = options_.photometric_alignment;
    if (blur_px_ >= 0) {
      photometric.initial_blur_px = blur_px_;
      photometric.initial_anisotropy_px2 = blur_anisotropy_px2_;
    }
    photometric.initial_response_exponent = response_exponent_;
    // The exponent is the camera's: fitted on every frame until the estimate has settled, then on
    // one frame in response_refit_every (each fit costs ~50 % more iterations), held on the others.
    photometric.response_exponent = photometric.response_exponent &&
                                    (response_fits_ < options_.response_learning_frames ||
                                     frames_since_response_fit_ + 1 >= options_.response_refit_every);
    PhotometricAlignment dense = align_marker_surface(map_.surface, frame, camera_, refined.pose, photometric);
    // A curve far from the camera's took up something else (faces that look different from a far
    // render), or the fit did not settle with it free: the frame is aligned again with the
    // camera's curve held.
    if (photometric.response_exponent &&
        (!dense.ok || std::abs(dense.response_exponent - response_exponent_) > options_.response_stray)) {
      photometric.response_exponent = false;
      dense = align_marker_surface(map_.surface, frame, camera_, refined.pose, photometric);
    }
    if (dense.ok) {
      r.frame_response_exponent = dense.response_exponent;
      r.response_fitted = photometric.response_exponent;
      r.camera_from_marker = refined.pose = dense.pose;
      r.covariance = dense.covariance;
      r.surface_pixels = dense.pixels;
      r.photometric_rms = dense.rms;
      r.frame_blur_px = dense.blur_px;
      r.frame_blur_anisotropy_px2 = dense.anisotropy_px2;
      Eigen::Matrix2Xd ideal = image;  // the corners are ideal pixels already, features are not
      if (r.corners == 0)
        for (Eigen::Index k = 0; k < ideal.cols(); ++k) ideal.col(k) = camera_.ideal_pixel(image.col(k));
      r.pose_rms_px = std::sqrt(geometry::detail::residuals(object, ideal, camera_, dense.pose).colwise().squaredNorm().mean());
    } else {
      r.photometric_message = dense.message;
    }
  }

  // Joints: the marker's pose in the chamber, through the camera's, and the inverse kinematics.
  const Eigen::Isometry3d chamber_from_marker = tree_.chamber_from_camera(joints_) * isometry_of(refined.pose);
  InverseKinematicsOptions kopt;
  kopt.length_scale_mm = options_.ik_length_scale_mm;
  const InverseKinematicsResult ik = solve_inverse_kinematics(tree_, "marker", chamber_from_marker, solved_, joints_, kopt);
  r.ik_error_mm = ik.position_error_mm;
  r.ik_error_deg = ik.rotation_error_deg;
  if (ik.position_error_mm > options_.max_ik_error_mm)
    return lost("the measured marker pose is " + fmt(ik.position_error_mm) + " mm from any the stage can reach");

  // A sudden jump is accepted only once the following frames confirm it.
  const Eigen::Isometry3d last = tree_.chamber_from_frame("marker", joints_);
  const Eigen::Isometry3d now = tree_.chamber_from_frame("marker", ik.q);
  const double jump_mm = (now.translation() - last.translation()).norm();
  const double jump_deg = geometry::rotation_angle_deg(last.linear(), now.linear());
  if (measured_ && (jump_mm > options_.max_jump_mm || jump_deg > options_.max_jump_deg)) {
    const geometry::Pose candidate = pose_of(now);
    const bool agrees = jump_candidate_ && (jump_candidate_->t - candidate.t).norm() < options_.max_jump_mm / 3 &&
                        geometry::rotation_angle_deg(jump_candidate_->R, candidate.R) < options_.max_jump_deg / 3;
    jump_votes_ = agrees ? jump_votes_ + 1 : 1;
    jump_candidate_ = candidate;
    if (jump_votes_ < options_.jump_confirmations) {
      r.status = FrameStatus::lost;
      r.message = "sudden jump of " + fmt(jump_mm) + " mm, " + fmt(jump_deg, 2) +
                  " deg from the last good frame: waiting for the next frames to confirm it";
      r.joints = joints_;
      return r;
    }
  }
  jump_candidate_.reset();
  jump_votes_ = 0;

  // The paper's figure of merit: the inliers reprojected through the joints' configuration.
  r.joints = ik.q;
  r.camera_from_marker_kinematic = kinematic_pose(ik.q);
  double sum = 0;
  for (int k = 0; k < object.cols(); ++k) {
    const Eigen::Vector3d c = r.camera_from_marker_kinematic * Eigen::Vector3d(object.col(k));
    sum += (camera_.pixel(Eigen::Vector2d(c.x() / c.z(), c.y() / c.z())) - camera_.ideal_pixel(image.col(k))).norm();
  }
  r.reprojection_px = sum / std::max<Eigen::Index>(1, object.cols());

  std::vector<std::string> doubts;
  const double sigma_mm = std::sqrt(r.covariance.diagonal().tail<3>().maxCoeff());
  if (r.inliers < options_.confident_inliers) doubts.push_back(std::to_string(r.inliers) + " inliers");
  if (r.pose_rms_px > options_.confident_rms_px) doubts.push_back("RMS " + fmt(r.pose_rms_px, 2) + " px");
  if (sigma_mm > options_.confident_sigma_mm) doubts.push_back("position sigma " + fmt(sigma_mm) + " mm");
  if (ik.position_error_mm > options_.confident_ik_error_mm)
    doubts.push_back("the stage reaches the pose only within " + fmt(ik.position_error_mm) + " mm");
  for (const std::string& j : ik.at_limit) doubts.push_back(j + " at its limit");
  r.status = doubts.empty() ? FrameStatus::tracked : FrameStatus::low_confidence;
  for (std::size_t i = 0; i < doubts.size(); ++i) r.message += (i ? ", " : "") + doubts[i];

  // The new state: joints, pose for the next prediction, and the inliers for t -> t+1.
  joints_ = ik.q;
  pose_ = refined.pose;
  radius_px_ = options_.guided.radius_px;
  lost_streak_ = 0;
  measured_ = true;
  if (r.surface_pixels > 0) {
    blur_px_ = r.frame_blur_px;
    blur_anisotropy_px2_ = r.frame_blur_anisotropy_px2;
    if (r.response_fitted) {
      // A running mean over the first fits, then a moving one (the camera may warm up).
      const double share = std::max(options_.response_learning, 1.0 / (response_fits_ + 1));
      response_exponent_ += share * (r.frame_response_exponent - response_exponent_);
      ++response_fits_;
      frames_since_response_fit_ = 0;
    } else {
      ++frames_since_response_fit_;
    }
  }
  previous_ = {};
  previous_.features.descriptors.resize(static_cast<Eigen::Index>(alive.size()), current.descriptors.cols());
  for (std::size_t k = 0; k < alive.size(); ++k) {
    const Candidate& c = candidates[alive[k]];
    previous_.features.features.push_back(current.features[c.feature]);
    previous_.features.descriptors.row(static_cast<Eigen::Index>(k)) = current.descriptors.row(c.feature);
    previous_.points.push_back({c.xyz, c.plane});
  }
  return r;
}

}  // namespace semtwin::mapping
