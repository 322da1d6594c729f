// The simulated plant: a motorised set-up's true state, hidden from the controller. It takes the
// same step commands as real actuators and moves the way open-loop drives do:
//  - stick-slip channels (Kleindiek MM3A-like): a step's size differs by direction (each
//    channel's forward and backward factors drawn within +-30 % of nominal), varies from step to
//    step, and shrinks under load (a prismatic channel pushing upwards, a revolute one holding
//    its arm out horizontally);
//  - steppers (a motorised stage without encoders): a lead screw's pitch error, backlash taken up
//    on every reversal, and a slow drift (thermal, creep);
//  - both take a command only after a latency.
// Time is simulated: it passes only through wait_s() (the simulated camera's frames call it).
//
//   SimulatedPlant plant(setup, {.seed = 3});
//   plant.move_steps("stage.x", 500);  plant.wait_s(0.5);
//   Configuration truth = plant.truth();   // for rendering the camera's view, never for control
#pragma once

#include <cstdint>
#include <deque>
#include <random>
#include <string>
#include <vector>

#include "control/actuators.hpp"
#include "kinematics/kinematic_tree.hpp"

namespace semtwin::control {

struct PlantOptions {
  std::uint64_t seed = 1;
  double latency_s = 0.005;             // from a command's arrival to its first effect
  // Stick-slip channels.
  double stick_slip_direction = 0.30;   // forward / backward step factors drawn within 1 +- this
  double stick_slip_jitter = 0.10;      // relative standard deviation of one step's size
  double stick_slip_load_loss = 0.30;   // share of a step lost at full load
  // Steppers. A lead-screw stage without encoders: 10 um of backlash and 1 % of pitch error at
  // 0.5 um a step, a thermal drift of up to 0.25 um/s (rotations: 0.0005 deg/s).
  double stepper_pitch_error = 0.01;    // relative, drawn per axis within +- this
  double stepper_backlash_steps = 20;   // dead band taken up on a reversal (nominal)...
  double stepper_backlash_spread = 0.3; // ...each axis' drawn within +- this share of it
  double stepper_drift_mm_per_s = 2.5e-4;   // per axis, a constant rate drawn within +- this...
  double stepper_drift_deg_per_s = 5e-4;    // ...for a revolute axis
};

class SimulatedPlant : public Actuators {
 public:
  // Starts at `start` (default: the set-up's home), counted positions zero there. Throws
  // InvalidInput for a set-up without actuators or options out of range.
  SimulatedPlant(const Setup& setup, const PlantOptions& options = {});
  SimulatedPlant(const Setup& setup, const Configuration& start, const PlantOptions& options = {});

  void move_steps(const std::string& joint, long long steps) override;
  void stop(const std::string& joint) override;
  void emergency_stop() override;
  void reset() override;
  AxisStatus status(const std::string& joint) override;
  double now_s() override { return time_s_; }
  void wait_s(double seconds) override;

  // The true configuration (every joint; those not actuated stay where they started).
  Configuration truth() const;
  const KinematicTree& kinematics() const { return tree_; }
  // When the last step of any axis happened (simulated s; -1 before any).
  double last_step_s() const { return last_step_s_; }
  long long true_steps_taken() const { return steps_taken_; }

 private:
  struct Command {
    double at_s;
    enum Kind { move, stop } kind;
    long long steps;
  };
  struct AxisState {
    std::deque<Command> pending;   // not yet in effect (latency)
    long long counted = 0;         // the driver's count
    long long remaining = 0;       // steps still to make, signed
    double next_step_s = 0;
    double motor = 0;              // stepper: motor position, steps
    double load = 0;               // true position in steps of nominal size (stepper: the carriage)
    double forward = 1, backward = 1, pitch = 1, drift = 0, backlash = 0;  // drawn once per axis
    MotionState state = MotionState::idle;
    std::string message;
  };
  void advance_to(double t);
  void take_step(std::size_t i, int direction, double t);
  double true_value(std::size_t i) const;
  AxisState& state_of(const std::string& joint);

  KinematicTree tree_;
  PlantOptions options_;
  Configuration start_;
  std::vector<AxisState> state_;
  std::mt19937_64 rng_;
  double time_s_ = 0, last_step_s_ = -1;
  long long steps_taken_ = 0;
  bool emergency_ = false;
};

// "sim" or "sim:SEED": the plant options for a command line's --plant; InvalidInput otherwise.
PlantOptions parse_plant_spec(const std::string& spec);

}  // namespace semtwin::control
