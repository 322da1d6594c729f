// Architecture A, one captured frame at a time: the marker's features are matched to the
// reference map (real-to-virtual) and to the previous frame (t -> t+1), filtered as in the paper
// (static background, outside the marker's predicted surface, off the marker's plane
// homographies), turned into the marker's pose (coplanar POSIT, then refinement on all marker
// planes) and, through the camera's pose in the chamber and the inverse kinematics, into the
// values of the joints that carry the marker.
//
//   FrameMapper mapper(setup, map);              // starts from the map's configuration
//   FrameResult r = mapper.process(frame);       // r.status, r.joints, r.reprojection_px ...
//
// A frame that cannot be mapped is a status (lost), never an exception, and leaves the mapper's
// state (last good configuration and pose) as it was.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "features/matcher.hpp"
#include "features/surf.hpp"
#include "geometry/camera.hpp"
#include "geometry/estimate_pose.hpp"
#include "kinematics/inverse_kinematics.hpp"
#include "kinematics/kinematic_tree.hpp"
#include "mapping/correspondences.hpp"
#include "mapping/guided_matching.hpp"
#include "mapping/jump_gate.hpp"
#include "mapping/marker_model.hpp"
#include "mapping/marker_pose.hpp"
#include "mapping/patch_alignment.hpp"
#include "mapping/reference_map.hpp"

namespace semtwin::mapping {

enum class FrameStatus { tracked, low_confidence, lost };
const char* to_string(FrameStatus status);

struct MapperOptions {
  SurfOptions surf = mapping_surf_options();
  MatchOptions match;                 // global matching, when nothing predicts the marker's place
  GuidedMatchOptions guided;          // matching near the predicted places, while tracking
  double acquire_radius_px = 60;      // the guide's radius from a start or after a lost frame...
  int global_after_lost = 2;          // ...and global matching after this many lost frames in a row
  bool frame_to_frame = true;         // also match to the previous frame's marker features
  double roi_margin_px = 25;          // around the marker's predicted outline
  double static_px = 0.25;            // a point that moved less than this between frames is static...
  double moving_px = 1.0;             // ...when the marker's points moved more than this (median)
  double homography_threshold_px = 3.0;
  int min_plane_points = 6;           // planes with fewer points are checked by the final reprojection
  double inlier_threshold_px = 2.0;   // final reprojection error of an inlier
  int min_matches = 8;
  int min_inliers = 8;
  // Below or above these a tracked frame is reported low-confidence.
  int confident_inliers = 15;
  double confident_rms_px = 1.0;
  // Largest standard deviation of the marker's position: about three times a good single frame's
  // at the reference set-up (0.06-0.15 mm, mostly along the line of sight), so that only frames
  // the photometric step found weak are doubted (at 0.05 every good frame was).
  double confident_sigma_mm = 0.3;
  double confident_ik_error_mm = 0.05;
  double max_ik_error_mm = 0.5;       // the stage cannot reach the measured pose: lost
  double max_jump_mm = 3.0;           // a larger move in one frame is a jump...
  double max_jump_deg = 10.0;
  int jump_confirmations = 2;         // ...accepted once this many frames agree on it
  double ik_length_scale_mm = 10.0;
  // Sub-pixel alignment of the marker's corners between the reference render and the frame, from
  // the feature-based pose: the precise last step (0 passes: features only).
  int corner_passes = 2;
  int min_corners = 8;
  double corner_inlier_px = 0.75;
  PatchAlignmentOptions corner_alignment;
  // Then the marker's every textured pixel aligned on linear radiance (photometric_alignment.hpp),
  // the frame linearised by the camera's response from the set-up: the final pose when it
  // settles within max_shift_px of the corners' pose.
  bool photometric = true;
  PhotometricOptions photometric_alignment;
  // The photometric step's response exponent is the camera's: fitted on every frame until
  // response_learning_frames fits, then on one frame in response_refit_every (a fit takes ~50 %
  // more iterations) and held at the estimate on the others. A frame's fit that strays further
  // than response_stray from the estimate took up something else (faces that look different in a
  // far render): that frame is aligned again with the estimate held.
  int response_learning_frames = 10;
  int response_refit_every = 10;
  double response_stray = 0.35;
  double response_learning = 0.2;  // the moving mean's share of each fit, after the first ones
};

struct FrameResult {
  FrameStatus status = FrameStatus::lost;
  std::string message;                   // why, when not tracked
  Configuration joints;                  // full configuration on the joints' steps (the last good one when lost)
  Configuration measured_joints;         // the same before the snap to the steps (finer than a step)
  geometry::Pose camera_from_marker;     // measured by the pose estimate
  geometry::Pose camera_from_marker_kinematic;  // as the joints put it
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();
  double pose_rms_px = 0;                // reprojection RMS of the measured pose over the inliers
  double reprojection_px = 0;            // mean reprojection error through the joints (the paper's)
  double ik_error_mm = 0, ik_error_deg = 0;
  int features = 0, matches = 0, inliers = 0;
  int corners = 0;                       // aligned marker corners the final pose rests on (0: features)
  int surface_pixels = 0;                // marker pixels of the photometric alignment (0: not used)
  double photometric_rms = 0;            // its residual RMS, linear radiance: the frame's disparity from the
                                         // twin's render (0 when not used)
  std::string photometric_message;       // why it was not used, when it was tried
  double frame_blur_px = 0;              // the photometric step's blur of the frame over the render's
  double frame_blur_anisotropy_px2 = 0;  // and its anisotropy, (var_x - var_y) / 2
  double frame_response_exponent = 1;    // the power that undid the camera's curve beyond the set-up's
  bool response_fitted = false;          // that power was fitted on this frame (not held)
  Region roi;
  // For debugging images: every correspondence considered (frame pixel, marker mm, plane, source:
  // a CorrespondenceSource) and the stage at which each was dropped (a Dropped: 0 kept to the end).
  Eigen::Matrix2Xd frame_px;
  Eigen::Matrix3Xd marker_xyz;
  std::vector<int> plane, source, dropped_at;
  std::vector<Eigen::Vector2d> predicted_outline;  // empty without a prediction
  Eigen::Matrix2Xd corner_px;            // aligned corners in the frame (pixels as measured), and their marker mm
  Eigen::Matrix3Xd corner_xyz;
};

class FrameMapper {
 public:
  // `start` is the configuration the frames begin near (default: the map's, given as `map_joints`).
  FrameMapper(const Setup& setup, ReferenceMap map, const Configuration& map_joints,
              const MapperOptions& options = {});

  // Replaces the reference map (e.g. re-rendered nearer the current configuration).
  void set_reference(ReferenceMap map);
  // Forget the tracking state and start again from a known configuration.
  void reset(const Configuration& joints);
  // The camera's pose corrected (a camera registration, `registered` differing from the set-up
  // only there), the set-up standing at `known`: what the frames taught of the camera itself
  // (its response, its blur) and the last frame's features are kept, the joints start at `known`.
  void move_camera(const Setup& registered, const Configuration& known);

  FrameResult process(const GrayImage& frame);

  // The response exponent held where it is (no more fits) or learnt again. A fit on a noisy frame
  // reads higher than on a still: noise through the convex linearising curve brightens the dark
  // faces (on the IR camera model a single frame learns 1.025-1.035 where 32-frame stills fit
  // 0.99), and each 0.01 of exponent moves the marker ~10 um along the line of sight. A caller
  // whose stills must agree with each other (a registration and later measurements) holds it.
  void hold_response(bool held) { response_.held = held; }
  double response_exponent() const { return response_.exponent; }

  // Everything a frame changes, so that a frame can be processed again from where it started.
  struct State {
    Configuration joints;                // the last good configuration
    std::optional<geometry::Pose> pose;  // where the marker is expected: camera_from_marker (none: anywhere)
    double radius_px = 0;                // how far from its prediction a feature may be
    int lost_streak = 0;
    TrackedFeatures previous;            // the last good frame's inliers, for t -> t+1 matching
    bool measured = false;               // a frame has been mapped since the last reset
    JumpGate jump;
    // The camera's blur as the last good frame's photometric step found it (sigma < 0: none yet):
    // the optics' and electronics' property, so the next frame starts there (fewer iterations).
    double blur_px = -1, blur_anisotropy_px2 = 0;
  };
  State state() const { return state_; }
  void restore(const State& state) { state_ = state; }

  // camera_from_marker as the kinematics put it at a configuration.
  geometry::Pose kinematic_pose(const Configuration& q) const;

  const Configuration& configuration() const { return state_.joints; }
  const std::vector<std::string>& solved_joints() const { return solved_; }
  const KinematicTree& kinematics() const { return tree_; }
  const geometry::Camera& camera() const { return camera_; }
  const MarkerModel& marker() const { return marker_; }
  const ReferenceMap& reference() const { return map_; }

 private:
  // The stages of process(), in its order.
  struct Prediction {  // where the last good pose puts the known points (empty: no prediction)
    Eigen::Matrix2Xd map_px, previous_px;
    bool to_previous = false;  // match to the previous frame's inliers too
  };
  struct Refined {
    geometry::RefinedPose pose;
    PosePoints support;  // the points it rests on: the aligned corners, else the feature inliers
  };
  Prediction predict(FrameResult& r) const;
  SurfFeatures detect(const GrayImage& frame, const Region& roi, const Eigen::Matrix2Xd& map_predicted,
                      const Eigen::Matrix2Xd& previous_predicted) const;
  std::vector<Match> match(const SurfFeatures& frame, const SurfFeatures& known, const Eigen::Matrix2Xd& predicted) const;
  Refined refine(const GrayImage& frame, const MarkerPose& pose, FrameResult& r) const;
  void align_photometrically(const GrayImage& frame, const PosePoints& support, geometry::RefinedPose& refined,
                             FrameResult& r) const;
  InverseKinematicsResult solve_joints(const geometry::Pose& camera_from_marker) const;  // off the steps
  double kinematic_reprojection_px(const Configuration& q, const PosePoints& support) const;
  void judge(FrameResult& r, const InverseKinematicsResult& ik) const;
  FrameResult lose(FrameResult& r, std::string why);
  void keep(const FrameResult& r, const geometry::Pose& camera_from_marker, const SurfFeatures& frame,
            const std::vector<Correspondence>& list, const std::vector<int>& inliers);

  // Fixed by the set-up and the map.
  KinematicTree tree_;
  geometry::Camera camera_;
  int width_, height_;
  MarkerModel marker_;
  ReferenceMap map_;
  MapperOptions options_;
  std::vector<std::string> solved_;
  // Changed by every frame.
  State state_;
  // The camera's response beyond the set-up's, as the frames' photometric steps found it: the
  // camera's property, kept through reset and restore.
  struct ResponseEstimate {
    double exponent = 1;
    int fits = 0, since_fit = 0;
    bool held = false;
  } response_;
};

}  // namespace semtwin::mapping
