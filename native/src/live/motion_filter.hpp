// A Kalman filter over the mapped joints, constant velocity driven by white acceleration: a single
// moving frame is noise-limited (its pose covariance says how much), and a stage turned by hand
// moves smoothly between stops. The filter follows a knob turn within a few frames and, at rest,
// averages frames as the covariances allow.
//
// One acceleration density cannot do both: one fast enough for a knob's start averages only a
// few frames at rest. So two models run side by side, an interacting multiple model (IMM, Blom
// and Bar-Shalom): "turning", constant velocity with the hand-knob density, and "at rest", no
// velocity and a slow random walk of the position, each frame weighing them by how well each
// predicted it. At rest the rest model wins and the filter averages over a second or more; the
// frames of a turn do not fit it and the turning model takes over within a few frames.
//
//   MotionFilter f(n, process_noise);          // per joint: acceleration density, unit^2 / s^3
//   f.update(t, z, R);  f.position(); f.sigma();
#pragma once

#include <vector>

#include <Eigen/Core>

namespace semtwin::live {

struct MotionFilterOptions {
  // Spectral density of the acceleration per joint (mm^2/s^3 or deg^2/s^3): how fast a velocity
  // may change. Hand knobs start and stop a 0.5 mm/s move within a fraction of a second.
  Eigen::VectorXd acceleration_density;
  // A measurement further than this many sigma from the prediction (Mahalanobis, over all joints)
  // is set aside; `restart_after` of them in a row restart the filter there: the stage was moved
  // faster than the model allows (or a jump was confirmed by the mapper), and lagging behind would
  // be worse than starting over. Fewer are bad frames (a single frame's covariance is not always
  // right about its shape), which must not drag the twin along.
  double restart_sigma = 12.0;
  int restart_after = 3;
  double initial_velocity_sigma = 1.0;  // per second, in each joint's unit
  // The rest model's random walk of the position (unit^2 / s), as a fraction of each joint's
  // acceleration density (unit^2 / s^3): 2.5e-5 lets 4 mm^2/s^3 drift 10 um in a second. 0: one
  // model only (no IMM).
  double rest_density_fraction = 2.5e-5;
  double switch_rate_hz = 1.0;  // expected changes between turning and rest per second
};

class MotionFilter {
 public:
  explicit MotionFilter(const MotionFilterOptions& options);

  // The measurement z (joint values) at time t (s) with covariance R. The first call, a restart,
  // or time going backwards starts the state at z. Throws InvalidInput on a size mismatch or a
  // non-finite value.
  void update(double time_s, const Eigen::VectorXd& z, const Eigen::MatrixXd& R);
  // Forget everything (the next update starts afresh).
  void reset() { started_ = false; }
  // Start at a position known better than one frame tells (a camera registration: N frames at
  // a known configuration, so P is about R / N): the first frames after it then weigh as one of
  // N, not as one of two.
  void start_at(double time_s, const Eigen::VectorXd& x, const Eigen::MatrixXd& P);

  bool started() const { return started_; }
  Eigen::VectorXd position() const { return x_.head(n_); }
  Eigen::VectorXd velocity() const { return x_.tail(n_); }
  Eigen::MatrixXd position_covariance() const { return P_.topLeftCorner(n_, n_); }
  // How likely the rest model is now (0 with one model only).
  double rest_probability() const { return models_.size() > 1 ? mu_[1] : 0.0; }
  Eigen::VectorXd sigma() const { return position_covariance().diagonal().cwiseMax(0).cwiseSqrt(); }
  double time() const { return t_; }
  int restarts() const { return restarts_; }
  int set_aside() const { return set_aside_; }  // single frames beyond restart_sigma, not used
  // Where the filter expects the joints at a later time (no update).
  Eigen::VectorXd predict(double time_s) const;

 private:
  struct Model {
    bool at_rest = false;     // no velocity, the position a random walk of this density
    Eigen::VectorXd density;  // per joint: acceleration (turning) or walk (at rest)
    Eigen::VectorXd x;        // position, velocity
    Eigen::MatrixXd P;
  };
  void start(double time_s, const Eigen::VectorXd& z, const Eigen::MatrixXd& R);
  void check(double time_s, const Eigen::VectorXd& z, const Eigen::MatrixXd& R) const;  // throws InvalidInput
  void combine();
  MotionFilterOptions options_;
  int n_;
  bool started_ = false;
  double t_ = 0;
  std::vector<Model> models_;  // turning, then (IMM) at rest
  Eigen::VectorXd mu_;         // each model's probability
  Eigen::VectorXd x_;          // the combined estimate: position, velocity
  Eigen::MatrixXd P_;
  int restarts_ = 0;
  int set_aside_ = 0;
  int set_aside_in_a_row_ = 0;
};

}  // namespace semtwin::live
