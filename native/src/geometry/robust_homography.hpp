// A homography robust to wrong matches: LO-RANSAC with MSAC scoring.
//  - minimal samples of 4 are rejected before solving when three of them are (nearly) collinear in
//    either image, or when the four triangles they form do not all keep (or all flip) orientation,
//    which no homography with the points in front of both views can do (Chum et al., oriented
//    constraint);
//  - each model is scored by the MSAC cost averaged over all thresholds up to t (per match
//    1 - (1 - e/t)^2 for a forward transfer error e < t in dst pixels, 1 beyond; a minimal
//    sample's own 4 matches, which its model fits exactly, count as outliers), with early
//    bail-out once a model is already worse than the best sample, and early rejection of bad
//    models by a sequential probability ratio test on the matches within t, taken in a random
//    order (Matas & Chum 2005: eps = the best sample's inlier ratio, delta = the mean inlier
//    ratio seen in rejected models, A = 1000);
//  - every sample that beats the best sample so far (or comes within lo_margin of it) is locally optimised by re-weighted least
//    squares on that same cost, steps kept while the cost falls (LO-RANSAC, Chum, Matas, Kittler
//    2003, with the optimisation of MAGSAC-like scores), unless the sample's model maps the corners
//    of the source points' bounding box to within t of the best model (the same basin: its
//    optimisation would end there too); each least-squares DLT there minimises
//    the algebraic error under |third row of H| = 1, which reduces to a 3 x 3 eigenproblem;
//  - the number of iterations (models scored: samples refused by the checks do not count, up to
//    10 draws per iteration) adapts to the fraction w of matches within t / sqrt(2) of the best
//    model: log(1 - confidence) / log(1 - w^4);
//  - the result is refitted on its inliers by DLT, then (final_refinement) fitted at the matches'
//    own noise level: sigma from the median Sampson error of the matches within t, then
//    Levenberg-Marquardt on the Sampson error (noise in both images) over the matches within
//    min(t, 3 sigma), twice (on the forward error when src_measured is false); the inliers are
//    re-selected with the final H. A refit that leaves fewer than 4 inliers is dropped for the
//    model before it;
//  - with the matches' feature frames (the second overload) on pairs where few matches fit the
//    best model, the search also asks each match's scale and orientation to agree with a model's
//    local map (match_frames.hpp), and draws samples among matches of similar rotation and scale.
// Deterministic for a given seed.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "geometry/match_frames.hpp"

namespace semtwin::geometry {

struct RobustHomographyOptions {
  double threshold_px = 3.0;  // inlier if the forward transfer error is below this (dst pixels)
  double confidence = 0.999;  // probability of having drawn one all-inlier sample
  int max_iterations = 2000;
  int min_iterations = 10;
  bool local_optimisation = true;
  bool early_rejection = true;   // SPRT on the matches within t while scoring a sample's model
  double lo_margin = 0.1;        // local optimisation for samples within this fraction of the best sample's cost
  bool final_refinement = true;  // the Sampson-error LM at the noise level after the DLT refit
  // src measured in an image, with noise as dst's, in pixels: the final fit on the Sampson error.
  // false for exact source points (a model, e.g. a marker's plane in mm): on the forward error.
  bool src_measured = true;
  std::uint64_t seed = 0x5e3717;
  // With the matches' feature frames only (the MatchFrames overload): a match agrees with a model
  // if H's local map at it turns the source feature's orientation to within this angle of the
  // destination's, and scales by sqrt det J within this factor of the features' scale ratio
  // (Oxford pairs, matches within 3 px of the true H: on most pairs 90 % of them within 4-15
  // degrees and a factor 1.5).
  double frame_angle_tolerance_deg = 20;
  double frame_scale_tolerance = 2.0;
  // With frames: a minimal sample's other three matches are drawn among those whose own rotation
  // and scale ratio are within these of the first match's.
  double sample_angle_tolerance_deg = 40;
  double sample_scale_tolerance = 2.0;
  // With frames: lo_margin once the frames are on. (0.03: the same answers as 0.1 over 40 seeds
  // on the Oxford pairs that use the frames, with as many local optimisations as without frames;
  // 0 lost graf 1->5, SIFT, in 10 of 33 seeds.)
  double frame_lo_margin = 0.03;
};

struct RobustHomography {
  bool found = false;           // false: no sample gave a model with at least 4 inliers
  Eigen::Matrix3d H = Eigen::Matrix3d::Identity();  // dst ~ H src, H(2,2) = 1; valid only if found
  std::vector<std::uint8_t> inliers;  // one per correspondence, 1 = inlier of H
  int num_inliers = 0;
  int iterations = 0;           // models scored (samples that passed the checks and gave a homography)
  double inlier_rms_px = 0;     // RMS forward transfer error over the inliers
};

// Throws InvalidInput for fewer than 4 correspondences, different counts, non-finite coordinates or
// options out of range (threshold <= 0, confidence outside (0, 1), max_iterations < 1, lo_margin < 0).
RobustHomography find_homography(const Eigen::Matrix2Xd& src, const Eigen::Matrix2Xd& dst,
                                 const RobustHomographyOptions& options = {});

// The same, with each match's feature frames (scale ratio and both orientations, match_frames.hpp),
// used where the points alone are not enough: when the first min_iterations models leave fewer
// than a third of the matches close to the best (a random sample all inliers with probability
// under 1 %). From then on a match counts for a model in the search only if its frame agrees
// with it, a minimal sample's model must agree with its own four, and while the pair stays hard
// the samples are drawn among matches of similar rotation and scale. The final fit and the
// inliers are the points' alone, as in the call above. Where the points find a good model at once,
// the result is the one above, bit for bit. Throws as above, and for frames of the wrong length,
// non-finite angles, ratios <= 0 or tolerances out of range (frame angle outside (0, 90) degrees,
// sample angle outside (0, 180], scale factors <= 1, frame_lo_margin < 0).
RobustHomography find_homography(const Eigen::Matrix2Xd& src, const Eigen::Matrix2Xd& dst, const MatchFrames& frames,
                                 const RobustHomographyOptions& options = {});

// Levenberg-Marquardt on sum_i |H src_i - dst_i|^2 (H(2,2) fixed to 1), from H0: the fit when only
// dst is noisy. (find_homography's final fit is on the Sampson error, sampson_refinement.hpp.)
// At most `iterations` steps.
Eigen::Matrix3d refine_homography(const Eigen::Matrix3d& H0, const Eigen::Matrix2Xd& src,
                                  const Eigen::Matrix2Xd& dst, int iterations = 10);

}  // namespace semtwin::geometry
