// Architecture B's loop: the operator puts the twin where the stage should be (the set-point); the
// controller plans a collision-free way there (the collision world's motion limiter), commands
// bounded step moves, watches every camera frame while moving (lost tracking stops the motion
// within one frame), maps still frames once the motion has ended, and corrects until the mapped
// joints are within tolerance of the set-point or the set-point's frame budget is spent.
// Joints the camera does not see (a manipulator's channels: the IR camera maps the stage's marker
// only) are driven open loop, by counted steps.
//
//   Controller c(setup, plant, camera, start, {.log_path = "control.log"});
//   ControlResult r = c.go_to(setpoint);   // r.status reached / refused / stopped / timeout, r.reason
//
// Never commands a configuration the collision world refuses; never sends more steps at once
// than an actuator's max_steps_per_command.
#pragma once

#include <atomic>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "collision/collision_world.hpp"
#include "collision/motion_limit.hpp"
#include "control/across_sight_noise.hpp"
#include "control/actuators.hpp"
#include "control/camera_measurement.hpp"
#include "control/depth_bias_direction.hpp"
#include "control/step_camera_estimate.hpp"
#include "control/control_log.hpp"

namespace semtwin::control {

struct ControlOptions {
  double tolerance_mm = 0.004;      // the measured error a prismatic joint must settle within...
  double tolerance_deg = 0.02;      // ...and a revolute one
  int max_moves = 8;                // the first move and its corrections, per set-point
  int timeout_frames = 2000;        // camera frames per set-point
  int settle_frames = 32;           // still frames averaged for a measurement at rest
  int settle_delay_frames = 1;      // frames let pass after the motion ends (ringing), not mapped
  bool watch_while_moving = true;   // map every frame while moving (needed to stop on lost tracking)
  double max_lost_s = 0;            // lost tracking tolerated this long while moving (0: the first lost frame)
  double max_low_confidence_s = 1.0;  // low-confidence tracking tolerated this long while moving
  // After such a stop the loop goes on if still frames at rest are tracked again, this many times
  // per set-point; else (or still lost at rest) the set-point ends stopped.
  int max_interruptions = 2;
  double clearance_mm = 0.05;       // the plan keeps this far from contact
  // The mapping's depth error along the line of sight (1 sigma, mm): what still frames do not
  // average out, and how much it changes from one set-point to the next (tens of um within a
  // millimetre and a few degrees of home; docs/control.md).
  double depth_bias_sigma_mm = 0.05;
  // The camera's still measurements err across the line of sight by at least this (1 sigma, mm),
  // whatever their disagreements with the estimate say (AcrossSightNoise's floor_mm).
  double camera_across_floor_mm = 0.003;
  // The longest segment of a move (each within the reach of a reference rendered at its end, so
  // that every frame on the way is tracked); only the last segment is settled and measured.
  double segment_mm = 0.6;
  double segment_deg = 1.0;
  double reference_drift_mm = 0.3;  // the reference is rendered again at the next command's end
  double reference_drift_deg = 0.5; // when it lies this far from the last reference
  std::string log_path;             // every command and measurement ("" : in memory only)
  MeasurementOptions measurement;
};

enum class ControlStatus { reached, refused, stopped, timeout };
const char* to_string(ControlStatus status);

struct ControlResult {
  ControlStatus status = ControlStatus::refused;
  std::string reason;
  Configuration setpoint;            // as asked, validated
  Configuration goal;                // where it went: the set-point, or where the limiter stopped the plan
  Configuration measured;            // camera-measured joints; counted values for the joints it does not see
  Eigen::VectorXd error;             // goal - measured, every joint (0 where not actuated)
  std::string blocked_a, blocked_b;  // the pair that stopped the plan, if one did
  long long steps = 0;               // steps commanded
  int frames = 0;                    // camera frames taken
  int moves = 0;
  int interruptions = 0;             // motions stopped on the way by lost tracking
  double time_s = 0;                 // on the actuators' clock
};

// What the UI shows of the loop, safe to read from another thread.
struct LoopState {
  std::string phase = "idle";  // idle, planning, moving, settling, settled, stopped
  std::string message;
  Configuration goal, estimate;
  Eigen::VectorXd error;
  int frames = 0;
  long long steps = 0;
};

class Controller {
 public:
  // The stage is at `start` (known: the set-up's home after homing). Renders the first reference
  // and registers the camera there.
  Controller(const Setup& setup, Actuators& actuators, FrameGrabber& camera, const Configuration& start,
             const ControlOptions& options = {});

  // The set-point over the whole configuration.
  ControlResult go_to(const Configuration& setpoint);
  // Named joints; the others keep the last set-point's values.
  ControlResult go_to(const std::map<std::string, double>& values);

  // From any thread: the motion stops at the next frame, the actuators' emergency stop is
  // engaged and later set-points are refused until reset_emergency().
  void emergency_stop();
  void reset_emergency();
  bool emergency() const { return emergency_; }

  LoopState state() const;
  const Configuration& estimate() const { return estimate_; }
  const Configuration& last_setpoint() const { return last_setpoint_; }
  const ControlLog& log() const { return log_; }
  ControlLog& log() { return log_; }
  const std::vector<int>& closed_loop_joints() const { return closed_; }
  const std::vector<int>& open_loop_joints() const { return open_; }
  const KinematicTree& kinematics() const { return tree_; }
  const CollisionWorld& world() const { return world_; }

 private:
  ControlResult finish(ControlResult r, ControlStatus status, const std::string& reason);
  bool within_tolerance(const Eigen::VectorXd& error) const;
  Eigen::VectorXd error_to(const Configuration& goal) const;
  void set_phase(const std::string& phase, const std::string& message = "");
  std::string pair_names(int a, int b) const;
  // Stops every axis and lets frames pass until nothing moves; true when it stopped in time.
  void halt(ControlResult& r, const std::string& why);
  Measurement ring_down_and_measure(ControlResult& r);

  // go_to's stages. A set-point ends (an Ending) with a status and its reason; a stage returning
  // nullopt lets the loop go on.
  struct Ending {
    ControlStatus status;
    std::string reason;
  };
  using Steps = std::vector<long long>;  // per configuration index
  // Why the set-point is refused (nullopt: taken); sets r.setpoint to the validated set-point.
  std::optional<std::string> refusal(const Configuration& setpoint, ControlResult& r);
  // The goal the motion limiter lets the stage reach towards r.setpoint (into r.goal) and why not
  // the set-point itself (empty: the set-point).
  std::string plan_goal(ControlResult& r, const MotionOptions& mo);
  // Bounded steps towards the goal (a joint within tolerance is left alone), scaled to one segment
  // where the way is longer than the camera can follow (`segment`).
  Steps bounded_steps(const Eigen::VectorXd& error, bool& segment) const;
  // Where the steps take the estimate.
  Configuration commanded_end(const Steps& steps) const;
  // The command checked by the motion limiter from the estimate and shortened to where it stops.
  MotionLimit limited(Steps& steps, const MotionOptions& mo);
  // The camera's reference rendered where the command should leave the stage, if it drifts far.
  void follow_reference(const Steps& steps);
  void command(const Steps& steps, ControlResult& r);
  // Every frame watched while anything moves; `interrupted` says why the motion was stopped.
  std::optional<Ending> watch_motion(ControlResult& r, std::string& interrupted);
  std::optional<Ending> axis_fault();
  // After an interruption: stopped, then still frames at rest must be tracked again.
  std::optional<Ending> recover(ControlResult& r, const std::string& interrupted, const Steps& counted_before);
  Steps counted_steps();  // the drivers' step counts, per configuration index
  // Still frames at rest; a lost measurement is taken again once, the mapping restarted at the
  // estimate: one averaged frame mapped to a wrong pose (seen: 3.4 mm and 60 deg off, the jump
  // gate holding it) is not the marker gone.
  Measurement measure_at_rest(ControlResult& r);
  // At rest: ring down, map still frames, fuse them into the estimate.
  std::optional<Ending> settle(ControlResult& r, const Steps& steps);
  // The estimate carried by counted steps, their error modelled by the drives' figures in the
  // set-up (Actuator::travel_error, reversal_error_steps, drift_per_s).
  void carry(const Steps& steps);
  // A measurement at rest weighed against the estimate (StepCameraEstimate): the camera's depth
  // against the counted steps, the steps' backlash against the camera's rotations.
  void fuse(const Measurement& m);
  // The estimate replaced by a measurement that says nothing of its precision.
  void restart_from(const Measurement& m);
  Eigen::VectorXd measured_closed(const Measurement& m) const;  // m's joints of closed_, in order
  void take_estimate();  // estimate_ from the estimator's closed-loop joints and the counted open ones

  Setup setup_;
  KinematicTree tree_;
  Actuators& actuators_;
  ControlOptions options_;
  ControlLog log_;
  CollisionWorld world_;
  CameraMeasurement eyes_;
  std::vector<int> closed_, open_;  // configuration indices
  Eigen::VectorXd closed_prismatic_;  // 1 for each closed-loop joint in mm, 0 for an angle
  std::vector<int> axis_of_;        // configuration index -> actuators().axes() index, -1 if not actuated
  Configuration estimate_, last_setpoint_;
  std::optional<StepCameraEstimate> estimator_;  // of estimate_[closed_]: the drives' errors, the camera's depth bias
  std::optional<DepthBiasDirection> bias_direction_;  // which way that bias goes, over closed_
  std::optional<AcrossSightNoise> across_noise_;      // how precise the camera is across it
  std::atomic<bool> emergency_{false};
  mutable std::mutex state_mutex_;
  LoopState state_;
};

// Open-loop dead reckoning on the same kind of plant: every actuated joint driven to the goal by
// counted steps, in commands no larger than its actuator takes, all joints together. Returns the
// steps commanded.
long long dead_reckon(Actuators& actuators, const Configuration& goal);

}  // namespace semtwin::control
