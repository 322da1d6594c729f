// Where the closed-loop joints are, from the steps the drivers counted and the camera's
// measurements at rest: a Kalman filter over the drives' own errors and the mapping's depth bias.
//
// A joint is where its counted steps put it plus its drive's error, and that error has a shape:
//   q = c + o + f+ U+ + f- U- + p,
// c the counted position, U+ and U- the travel counted forwards and backwards since the start;
// f+ and f- the drive's systematic travel error each way (a lead screw's pitch error is one
// number, f+ = f-; a stick-slip channel's steps differ by direction); p where the carriage sits in
// its dead band (backlash) of half-width h: a move by t takes p to p - t held within [-h, h], so
// a long move leaves the carriage h behind the motor, and a short reversal (|t| < 2h) does not
// move it at all; o an offset that drifts at a constant rate d. A measurement at rest is
// z = q + g b + v: g the joints' change for 1 mm more depth of the marker, b the mapping's depth
// bias there, v its noise, with the covariance the caller gives.
//
// Why this shape: the error of counted steps is bounded (out and back, a pitch error cancels; a
// reversal moves the carriage across its dead band, not further each time), and its parameters
// are the same everywhere. The camera across its line of sight teaches them, and they then carry
// the depth, which the camera's pose-dependent bias b (tens of um within a millimetre of home,
// averaged frames or not) cannot be trusted with. A random walk of the counted position instead
// (each move adding its travel error) forgets the steps after a few dozen moves and lets b back in
// (docs/control.md). Random travel error (a stick-slip step's spread) is still a random walk of o.
// The dead band is a clamp, so the filter is extended: each move's Jacobian takes the branch
// where p's estimate falls. A dead band modelled as a fixed reversal error instead (q = c + r s,
// s the last move's sign) says a short correction back moves the joint by t + 2h: on the
// benchmark's stage that model learnt 0.4 of the 5 um half-band and left every set-point 5-9 um
// off on the side it was approached from.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace semtwin::control {

// One joint's drive, in the joint's units (mm or degrees), each a 1 sigma.
struct DriveErrorModel {
  double travel_error = 0;         // systematic, a fraction of the travel
  bool same_both_ways = true;      // a lead screw's pitch (f+ = f-), or independent per direction
  double reversal = 0;             // half the dead band's width (nominal): how far a long move leaves the
                                   // carriage behind the motor
  double reversal_sigma = 0;       // that half-width's uncertainty
  double random_travel_error = 0;  // a fraction of each move's travel, independent move to move
  double drift_per_s = 0;          // the offset's rate of drift
};

class StepCameraEstimate {
 public:
  static constexpr double kUnknownBiasMm = 1.0;  // a new pose's depth bias, 1 sigma: not known

  // q: the joints at the start, each known to within `variance`; wraps: the joints that are
  // angles modulo 360 degrees (their innovations are taken the short way round); one drive per
  // joint; the depth bias starts at 0 with depth_bias_sigma_mm; the clock at t_s. InvalidInput on
  // sizes, a sigma not positive or a drive's figure negative or not finite.
  StepCameraEstimate(const Eigen::VectorXd& q, const Eigen::VectorXd& variance, std::vector<bool> wraps,
                     const std::vector<DriveErrorModel>& drives, double depth_bias_sigma_mm, double t_s = 0);

  Eigen::VectorXd joints() const;  // not wrapped: the caller keeps its range
  Eigen::VectorXd sigma() const;   // each joint's 1 sigma
  double depth_bias_mm() const { return x_[bias_index()]; }
  double depth_bias_sigma_mm() const;
  double depth_offset_mm() const { return x_[offset_index()]; }  // m (fuse)
  // Each drive's systematic travel error forwards and backwards and half its dead band, as learnt;
  // where each carriage sits in its dead band now (-reversal: pushed forwards).
  Eigen::VectorXd travel_error_forward() const { return x_.segment(block(kForward), n_); }
  Eigen::VectorXd travel_error_backward() const { return x_.segment(block(kBackward), n_); }
  Eigen::VectorXd reversal() const { return x_.segment(block(kHalfBand), n_); }
  Eigen::VectorXd play() const { return x_.segment(block(kPlay), n_); }

  // The counted travel that moves each joint by `change`, by the learnt drives: the dead band
  // taken up first where the move reverses (backlash compensation), the travel error taken out.
  // A short correction back would otherwise leave the carriage where it was.
  Eigen::VectorXd travel_for(const Eigen::VectorXd& change) const;

  // The clock moves on to t_s (not backwards): the offsets drift.
  void advance_to(double t_s);
  // A move by counted steps: the joints' counted `travel` (the carriages follow once their dead
  // band is taken up).
  void carry(const Eigen::VectorXd& travel);
  // A new set-point: the depth bias there is unknown, nothing of the last pose's is carried over.
  // The camera's bias has a mean over the poses (after the registration at home, +30 to +90 um
  // on the benchmark), which the drives' offset and drift along the line of sight cannot be told
  // apart from: a bias remembered from pose to pose as a zero-mean random walk let that mean seep
  // into the offset, and the loop drifted 8-10 um along the line of sight over 50 set-points.
  // Along the depth direction the camera then corrects within a pose only; the drives' model,
  // learnt across it, carries the joints from pose to pose.
  void let_depth_bias_change();
  // A measurement at rest: z with its noise's covariance (symmetric, positive definite) and g
  // (above). `translation_depth` (g's translations, its rotations 0; empty: none) is how the
  // camera's persistent depth offset m shows: its translations read m deeper than its rotations
  // say, at every pose away from where it was registered.
  void fuse(const Eigen::VectorXd& z, const Eigen::MatrixXd& noise, const Eigen::VectorXd& depth_direction,
            const Eigen::VectorXd& translation_depth = {});
  // The joints replaced by a measurement that says nothing of its precision, each joint's offset
  // now known to `sigma`; the drives' learnt errors and where each carriage sits in its dead band
  // are kept, the depth bias back to its prior.
  void restart(const Eigen::VectorXd& z, const Eigen::VectorXd& sigma);

 private:
  // The state: six blocks of one entry a joint, then the depth bias b and the depth offset m.
  enum Block { kOffset, kForward, kBackward, kHalfBand, kDrift, kPlay, kBlocks };
  Eigen::Index block(Block b) const { return b * n_; }
  Eigen::Index bias_index() const { return kBlocks * n_; }
  Eigen::Index offset_index() const { return kBlocks * n_ + 1; }
  Eigen::Index states() const { return kBlocks * n_ + 2; }
  Eigen::MatrixXd observation() const;  // n x state: the joints' dependence on the state
  void check_size(const Eigen::VectorXd& v, const char* what) const;
  void check_measurement(const Eigen::VectorXd& z, const Eigen::MatrixXd& noise, const Eigen::VectorXd& g) const;

  Eigen::Index n_;
  Eigen::VectorXd counted_, forward_, backward_;  // c, U+, U-
  Eigen::VectorXd x_;  // o, f+, f-, h, d, p (n each), b, m
  Eigen::MatrixXd P_;
  std::vector<bool> wraps_;
  std::vector<DriveErrorModel> drives_;
  double bias_variance_;
  double t_s_;
};

}  // namespace semtwin::control
