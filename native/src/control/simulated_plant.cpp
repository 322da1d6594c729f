#include "control/simulated_plant.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.hpp"

namespace semtwin::control {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
}

SimulatedPlant::SimulatedPlant(const Setup& setup, const PlantOptions& options)
    : SimulatedPlant(setup, KinematicTree(setup).home(), options) {}

SimulatedPlant::SimulatedPlant(const Setup& setup, const Configuration& start, const PlantOptions& options)
    : Actuators(setup), tree_(setup), options_(options), rng_(options.seed) {
  const bool ok = options.latency_s >= 0 && options.stick_slip_direction >= 0 && options.stick_slip_direction < 1 &&
                  options.stick_slip_jitter >= 0 && options.stick_slip_jitter < 0.5 &&
                  options.stick_slip_load_loss >= 0 && options.stick_slip_load_loss < 1 &&
                  options.stepper_pitch_error >= 0 && options.stepper_pitch_error < 0.5 &&
                  options.stepper_backlash_steps >= 0 && options.stepper_backlash_spread >= 0 &&
                  options.stepper_backlash_spread < 1 && options.stepper_drift_mm_per_s >= 0 &&
                  options.stepper_drift_deg_per_s >= 0;
  if (!ok)
    throw InvalidInput("SimulatedPlant: latency, backlash and drift must not be negative; the direction factor, "
                       "load loss, jitter, backlash spread and pitch error must stay below 1 (jitter, pitch below 0.5)");
  start_ = tree_.validated(start);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  // The backlash from a stream of its own: the other draws stay those of plants before it varied.
  std::mt19937_64 backlash_rng(options.seed ^ 0xba61a5ULL);
  for (const Axis& a : axes()) {
    AxisState s;
    if (a.actuator.drive == DriveType::StickSlip) {
      s.forward = 1.0 + options.stick_slip_direction * unit(rng_);
      s.backward = 1.0 + options.stick_slip_direction * unit(rng_);
    } else {
      s.pitch = 1.0 + options.stepper_pitch_error * unit(rng_);
      const double rate = std::string(a.unit) == "deg" ? options.stepper_drift_deg_per_s : options.stepper_drift_mm_per_s;
      s.drift = rate / a.step * unit(rng_);  // steps per second
      s.backlash = options.stepper_backlash_steps * (1.0 + options.stepper_backlash_spread * unit(backlash_rng));
    }
    state_.push_back(s);
  }
}

SimulatedPlant::AxisState& SimulatedPlant::state_of(const std::string& joint) {
  const Axis& a = axis(joint);
  return state_[static_cast<std::size_t>(&a - axes().data())];
}

void SimulatedPlant::move_steps(const std::string& joint, long long steps) {
  AxisState& s = state_of(joint);
  if (emergency_) throw Error("joint '" + joint + "': emergency stop engaged; reset() before moving");
  long long queued = s.counted + s.remaining;
  for (const Command& c : s.pending) queued += c.kind == Command::move ? c.steps : 0;
  check_command(axis(joint), queued, steps);
  if (steps == 0) return;
  s.pending.push_back({time_s_ + options_.latency_s, Command::move, steps});
  s.state = MotionState::moving;
  s.message.clear();
}

void SimulatedPlant::stop(const std::string& joint) {
  AxisState& s = state_of(joint);
  s.pending.push_back({time_s_ + options_.latency_s, Command::stop, 0});
}

void SimulatedPlant::emergency_stop() {
  emergency_ = true;  // the drives' power cut: no latency
  for (AxisState& s : state_) {
    s.pending.clear();
    s.remaining = 0;
    s.state = MotionState::idle;
    s.message = "emergency stop";
  }
}

void SimulatedPlant::reset() {
  emergency_ = false;
  for (AxisState& s : state_)
    if (s.state == MotionState::fault || !s.message.empty()) {
      s.state = MotionState::idle;
      s.message.clear();
    }
}

AxisStatus SimulatedPlant::status(const std::string& joint) {
  const AxisState& s = state_of(joint);
  return {s.state, s.counted, s.message};
}

void SimulatedPlant::wait_s(double seconds) {
  if (!(seconds >= 0) || !std::isfinite(seconds)) throw InvalidInput("SimulatedPlant::wait_s: expected a time of 0 s or more");
  advance_to(time_s_ + seconds);
}

double SimulatedPlant::true_value(std::size_t i) const {
  const Axis& a = axes()[i];
  return start_[a.joint_index] + state_[i].load * a.step;
}

Configuration SimulatedPlant::truth() const {
  Configuration q = start_;
  for (std::size_t i = 0; i < axes().size(); ++i) q[axes()[i].joint_index] = true_value(i);
  return tree_.wrapped(q);
}

void SimulatedPlant::take_step(std::size_t i, int direction, double t) {
  const Axis& a = axes()[i];
  AxisState& s = state_[i];
  const double before = s.load;
  if (a.actuator.drive == DriveType::StickSlip) {
    // Load: a prismatic channel pushing against gravity, a revolute one holding its load out level.
    const Configuration q = truth();
    const Joint& j = tree_.joint(a.joint_index);
    const Eigen::Vector3d axis = tree_.chamber_from_body(j.child, q).linear() * j.axis;
    double load = 0;
    if (j.type == JointType::Prismatic) load = std::max(0.0, direction * axis.z());
    else load = axis.cross(Eigen::Vector3d::UnitZ()).norm() * std::abs(std::cos(q[a.joint_index] * M_PI / 180.0));
    std::normal_distribution<double> jitter(1.0, options_.stick_slip_jitter);
    const double size = (direction > 0 ? s.forward : s.backward) * std::max(0.0, jitter(rng_)) *
                        (1.0 - options_.stick_slip_load_loss * load);
    s.load += direction * size;
  } else {
    // The motor turns one step; the carriage follows once the screw's dead band is taken up.
    const double half = 0.5 * s.backlash;
    s.motor += direction;
    const double carriage = s.load / s.pitch;
    if (s.motor - carriage > half) s.load = (s.motor - half) * s.pitch;
    else if (carriage - s.motor > half) s.load = (s.motor + half) * s.pitch;
  }
  s.counted += direction;
  ++steps_taken_;
  last_step_s_ = t;
  // End stops: the joint cannot leave its travel; the drive stalls there.
  if (!a.wraps) {
    const double v = true_value(i);
    if (v < a.lower || v > a.upper) {
      s.load = ((v < a.lower ? a.lower : a.upper) - start_[a.joint_index]) / a.step;
      if (s.load == before) {
        s.remaining = 0;
        s.state = MotionState::fault;
        s.message = std::string("at its end stop (") + (v < a.lower ? "lower" : "upper") + " limit)";
      }
    }
  }
}

void SimulatedPlant::advance_to(double t) {
  const double dt = t - time_s_;
  for (std::size_t i = 0; i < state_.size(); ++i) {
    const Axis& a = axes()[i];
    AxisState& s = state_[i];
    const double period = 1.0 / a.actuator.steps_per_s;
    for (;;) {
      const double t_cmd = s.pending.empty() ? kInf : s.pending.front().at_s;
      const double t_step = s.remaining != 0 ? s.next_step_s : kInf;
      if (std::min(t_cmd, t_step) > t) break;
      if (t_cmd <= t_step) {
        const Command c = s.pending.front();
        s.pending.pop_front();
        if (c.kind == Command::stop) {
          if (s.remaining != 0 || s.state == MotionState::moving) {
            s.remaining = 0;
            s.state = MotionState::idle;
            s.message = "stopped";
          }
        } else {
          if (s.remaining == 0) s.next_step_s = c.at_s;
          s.remaining += c.steps;
          s.state = s.remaining != 0 || !s.pending.empty() ? MotionState::moving : MotionState::done;
        }
        continue;
      }
      const int direction = s.remaining > 0 ? 1 : -1;
      take_step(i, direction, s.next_step_s);
      if (s.state == MotionState::fault) continue;
      s.remaining -= direction;
      s.next_step_s += period;
      if (s.remaining == 0 && s.pending.empty()) s.state = MotionState::done;
    }
    if (a.actuator.drive == DriveType::Stepper) s.load += s.drift * dt;  // slow, so its timing is not modelled
  }
  time_s_ = t;
}

PlantOptions parse_plant_spec(const std::string& spec) {
  PlantOptions o;
  if (spec == "sim") return o;
  if (spec.rfind("sim:", 0) == 0) {
    const std::string seed = spec.substr(4);
    if (!seed.empty() && seed.find_first_not_of("0123456789") == std::string::npos && seed.size() < 19) {
      o.seed = std::stoull(seed);
      return o;
    }
  }
  throw InvalidInput("--plant '" + spec + "': expected sim or sim:SEED (SEED a whole number)");
}

}  // namespace semtwin::control
