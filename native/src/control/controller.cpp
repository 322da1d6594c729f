#include "control/controller.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "collision/motion_limit.hpp"
#include "core/error.hpp"

namespace semtwin::control {

namespace {

std::string format_value(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6f", v);
  return buf;
}

std::string joints_text(const KinematicTree& tree, const Configuration& q, const std::vector<int>& joints) {
  std::ostringstream s;
  for (std::size_t k = 0; k < joints.size(); ++k)
    s << (k ? " " : "") << tree.joint_names()[joints[k]] << "=" << format_value(q[joints[k]]);
  return s.str();
}

}  // namespace

const char* to_string(ControlStatus status) {
  switch (status) {
    case ControlStatus::reached: return "reached";
    case ControlStatus::refused: return "refused";
    case ControlStatus::stopped: return "stopped";
    case ControlStatus::timeout: return "timeout";
  }
  return "?";
}

Controller::Controller(const Setup& setup, Actuators& actuators, FrameGrabber& camera, const Configuration& start,
                       const ControlOptions& options)
    : setup_(setup),
      tree_(setup_),
      actuators_(actuators),
      options_(options),
      log_(options.log_path),
      world_(setup_),
      eyes_(setup_, camera, start, options.measurement) {
  if (!(options.tolerance_mm > 0) || !(options.tolerance_deg > 0) || options.max_moves < 1 ||
      options.timeout_frames < 1 || options.settle_frames < 1 || options.settle_delay_frames < 0 ||
      !(options.max_lost_s >= 0) || !(options.max_low_confidence_s >= 0) || !(options.clearance_mm >= 0) ||
      !(options.reference_drift_mm > 0) || !(options.reference_drift_deg > 0) || !(options.segment_mm > 0) ||
      !(options.segment_deg > 0))
    throw InvalidInput("Controller: tolerances, drifts, moves, frame counts must be positive; delays, clearance and "
                       "tracking-loss times not negative");
  estimate_ = last_setpoint_ = tree_.validated(start);
  fused_ = 1;  // the registration's measurement
  axis_of_.assign(static_cast<std::size_t>(tree_.dof()), -1);
  for (std::size_t k = 0; k < actuators_.axes().size(); ++k) axis_of_[actuators_.axes()[k].joint_index] = static_cast<int>(k);
  const std::vector<int>& seen = eyes_.measured_joints();
  for (const Axis& a : actuators_.axes()) {
    const bool measured = std::find(seen.begin(), seen.end(), a.joint_index) != seen.end();
    (measured ? closed_ : open_).push_back(a.joint_index);
  }
  state_.goal = state_.estimate = estimate_;
  state_.error = Eigen::VectorXd::Zero(tree_.dof());
  log_.write(actuators_.now_s(), "start", "",
             "closed loop: " + joints_text(tree_, estimate_, closed_) + "; open loop: " + joints_text(tree_, estimate_, open_));
  const Eigen::VectorXd& offset = eyes_.registration_offset();
  log_.write(actuators_.now_s(), "register", "", "camera offset at the start: " + joints_text(tree_, offset, seen));
}

void Controller::set_phase(const std::string& phase, const std::string& message) {
  std::lock_guard<std::mutex> lock(state_mutex_);
  state_.phase = phase;
  state_.message = message;
}

LoopState Controller::state() const {
  std::lock_guard<std::mutex> lock(state_mutex_);
  return state_;
}

std::string Controller::pair_names(int a, int b) const {
  return world_.body_names()[a] + " and " + world_.body_names()[b];
}

Eigen::VectorXd Controller::error_to(const Configuration& goal) const {
  Eigen::VectorXd e = Eigen::VectorXd::Zero(tree_.dof());
  for (const std::vector<int>* set : {&closed_, &open_})
    for (int i : *set) {
      e[i] = goal[i] - estimate_[i];
      if (tree_.joint(i).wraps) e[i] = std::remainder(e[i], 360.0);
    }
  return e;
}

bool Controller::within_tolerance(const Eigen::VectorXd& error) const {
  for (int i : closed_) {
    const double tol = tree_.joint(i).type == JointType::Revolute ? options_.tolerance_deg : options_.tolerance_mm;
    if (std::abs(error[i]) > tol) return false;
  }
  for (int i : open_)
    if (std::abs(error[i]) > 0.5 * tree_.joint(i).step) return false;
  return true;
}

void Controller::emergency_stop() { emergency_ = true; }

void Controller::reset_emergency() {
  emergency_ = false;
  actuators_.reset();
  log_.write(actuators_.now_s(), "reset", "", "emergency stop cleared");
  set_phase("idle", "emergency stop cleared");
}

Measurement Controller::ring_down_and_measure(ControlResult& r) {
  // Let the stage ring down, then map still frames (an emergency stop cuts it short).
  for (int k = 0; k < options_.settle_delay_frames; ++k) {
    actuators_.wait_s(eyes_.frame_period_s());
    ++r.frames;
  }
  const Measurement m = eyes_.settled(options_.settle_frames, &emergency_);
  if (emergency_) actuators_.emergency_stop();
  else r.frames += m.frames;
  return m;
}

void Controller::halt(ControlResult& r, const std::string& why) {
  log_.write(actuators_.now_s(), "stop", "", why);
  try {
    actuators_.stop_all();
    for (int k = 0; k < 50 && actuators_.any_moving(); ++k) {
      actuators_.wait_s(eyes_.frame_period_s());
      ++r.frames;
    }
  } catch (const std::exception& e) {
    log_.write(actuators_.now_s(), "error", "", std::string("while stopping: ") + e.what());
  }
}

ControlResult Controller::finish(ControlResult r, ControlStatus status, const std::string& reason) {
  r.status = status;
  r.reason = reason;
  r.measured = estimate_;
  r.error = r.goal.size() ? error_to(r.goal) : Eigen::VectorXd::Zero(tree_.dof());
  log_.write(actuators_.now_s(), "result", "",
             std::string(to_string(status)) + (reason.empty() ? "" : ": " + reason) + "; steps " +
                 std::to_string(r.steps) + ", frames " + std::to_string(r.frames) + "; measured " +
                 joints_text(tree_, estimate_, closed_));
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    state_.phase = status == ControlStatus::reached ? "settled" : "stopped";
    state_.message = reason.empty() ? to_string(status) : reason;
    state_.estimate = estimate_;
    state_.error = r.error;
  }
  return r;
}

ControlResult Controller::go_to(const std::map<std::string, double>& values) {
  return go_to(tree_.with(last_setpoint_, values));
}

ControlResult Controller::go_to(const Configuration& setpoint_in) {
  ControlResult r;
  const double t0 = actuators_.now_s();
  r.setpoint = setpoint_in;
  set_phase("planning");
  log_.write(t0, "setpoint", "", joints_text(tree_, setpoint_in, closed_) + " " + joints_text(tree_, setpoint_in, open_));
  if (emergency_) return finish(r, ControlStatus::refused, "emergency stop engaged (reset it first)");
  if (setpoint_in.size() != tree_.dof())
    return finish(r, ControlStatus::refused, "a set-point of " + std::to_string(setpoint_in.size()) + " values for " +
                                                 std::to_string(tree_.dof()) + " joints");
  Configuration sp;
  try {
    sp = tree_.validated(setpoint_in);
  } catch (const InvalidInput& e) {
    return finish(r, ControlStatus::refused, e.what());
  }
  r.setpoint = sp;
  for (int i = 0; i < tree_.dof(); ++i)
    if (axis_of_[i] < 0 && std::abs(std::remainder(sp[i] - estimate_[i], tree_.joint(i).wraps ? 360.0 : 1e300)) > 0.5 * tree_.joint(i).step)
      return finish(r, ControlStatus::refused, "joint '" + tree_.joint_names()[i] + "' is not actuated: it moves by hand only");
  last_setpoint_ = sp;
  {
    const CollisionWorld::State at_setpoint = world_.pose(sp);
    const std::vector<PairDistance> hits = world_.colliding_pairs(at_setpoint);
    if (!hits.empty())
      return finish(r, ControlStatus::refused, "the set-point is in collision: " + pair_names(hits.front().a, hits.front().b));
  }
  MotionOptions mo;
  mo.clearance_mm = options_.clearance_mm;
  const MotionLimit plan = limit_motion(world_, estimate_, sp, mo);
  r.goal = plan.reached ? sp : plan.q;
  std::string blocked;
  if (!plan.reached) {
    if (plan.stopped_a >= 0) {
      r.blocked_a = world_.body_names()[plan.stopped_a];
      r.blocked_b = world_.body_names()[plan.stopped_b];
      blocked = "blocked by " + pair_names(plan.stopped_a, plan.stopped_b) + " at " +
                format_value(100.0 * plan.fraction) + " % of the way";
    } else if (!plan.start_collisions.empty()) {
      blocked = "the start is in collision: " + pair_names(plan.start_collisions.front().first, plan.start_collisions.front().second);
    } else {
      blocked = "the motion limiter gave up (" + std::to_string(plan.distance_queries) + " distance queries)";
    }
    log_.write(actuators_.now_s(), "plan", "", blocked + "; going to " + joints_text(tree_, r.goal, closed_));
  }
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    state_.goal = r.goal;
  }

  try {
    for (r.moves = 0; r.moves < options_.max_moves;) {
      const Eigen::VectorXd err = error_to(r.goal);
      {
        std::lock_guard<std::mutex> lock(state_mutex_);
        state_.error = err;
        state_.estimate = estimate_;
      }
      if (within_tolerance(err)) {
        r.time_s = actuators_.now_s() - t0;
        return finish(r, blocked.empty() ? ControlStatus::reached : ControlStatus::stopped, blocked);
      }
      if (emergency_) {
        actuators_.emergency_stop();
        r.time_s = actuators_.now_s() - t0;
        return finish(r, ControlStatus::stopped, "emergency stop");
      }
      // Bounded steps towards the goal; a joint already within tolerance is left alone.
      std::vector<long long> steps(static_cast<std::size_t>(tree_.dof()), 0);
      for (const std::vector<int>* set : {&closed_, &open_})
        for (int i : *set) {
          const Axis& a = actuators_.axes()[axis_of_[i]];
          const double tol = set == &open_ ? 0.5 * a.step
                             : tree_.joint(i).type == JointType::Revolute ? options_.tolerance_deg
                                                                         : options_.tolerance_mm;
          if (std::abs(err[i]) <= tol) continue;
          const long long cap = a.actuator.max_steps_per_command;
          steps[i] = std::max(-cap, std::min(cap, std::llround(err[i] / a.step)));
        }
      // A long way goes in segments the camera can follow (each within the reach of the reference
      // rendered at its end), on one straight line; only the last one is settled and measured.
      double scale = 1.0;
      for (int i : closed_) {
        const double limit = tree_.joint(i).type == JointType::Revolute ? options_.segment_deg : options_.segment_mm;
        const double travel = std::abs(static_cast<double>(steps[i]) * tree_.joint(i).step);
        if (travel > limit) scale = std::min(scale, limit / travel);
      }
      const bool segment = scale < 1.0;
      if (segment)
        for (int i : closed_) steps[i] = static_cast<long long>(std::trunc(static_cast<double>(steps[i]) * scale));
      // The command's end, checked by the motion limiter from where the stage is measured to be.
      Configuration target = estimate_;
      for (int i = 0; i < tree_.dof(); ++i) target[i] += static_cast<double>(steps[i]) * tree_.joint(i).step;
      target = tree_.wrapped(target);
      for (int i = 0; i < tree_.dof(); ++i)
        if (!tree_.joint(i).wraps) target[i] = std::min(tree_.joint(i).upper, std::max(tree_.joint(i).lower, target[i]));
      const MotionLimit check = limit_motion(world_, estimate_, target, mo);
      if (!check.reached) {
        for (long long& n : steps) n = static_cast<long long>(std::trunc(static_cast<double>(n) * check.fraction));
        log_.write(actuators_.now_s(), "limit", "",
                   "command shortened to " + format_value(100.0 * check.fraction) + " %" +
                       (check.stopped_a >= 0 ? " by " + pair_names(check.stopped_a, check.stopped_b) : ""));
      }
      bool any = false;
      for (long long n : steps) any = any || n != 0;
      if (!any) {
        r.time_s = actuators_.now_s() - t0;
        const std::string why = !check.reached && check.stopped_a >= 0
                                    ? "no collision-free step left: " + pair_names(check.stopped_a, check.stopped_b)
                                    : "the remaining error is below one step";
        return finish(r, blocked.empty() ? ControlStatus::timeout : ControlStatus::stopped,
                      blocked.empty() ? why : blocked);
      }
      Configuration commanded_end = estimate_;
      for (int i = 0; i < tree_.dof(); ++i) commanded_end[i] += static_cast<double>(steps[i]) * tree_.joint(i).step;
      commanded_end = tree_.wrapped(commanded_end);
      // The reference follows the stage: rendered where this command should leave it.
      double far_mm = 0, far_deg = 0;
      for (int i : eyes_.measured_joints()) {
        double d = std::abs(commanded_end[i] - eyes_.reference_configuration()[i]);
        if (tree_.joint(i).wraps) d = std::abs(std::remainder(d, 360.0));
        (tree_.joint(i).type == JointType::Revolute ? far_deg : far_mm) = std::max(
            tree_.joint(i).type == JointType::Revolute ? far_deg : far_mm, d);
      }
      if (far_mm > options_.reference_drift_mm || far_deg > options_.reference_drift_deg) {
        eyes_.set_reference(tree_.quantised(commanded_end));
        log_.write(actuators_.now_s(), "reference", "", joints_text(tree_, eyes_.reference_configuration(), eyes_.measured_joints()));
      }
      set_phase("moving");
      for (int i = 0; i < tree_.dof(); ++i) {
        if (steps[i] == 0) continue;
        actuators_.move_steps(tree_.joint_names()[i], steps[i]);
        r.steps += std::llabs(steps[i]);
        log_.write(actuators_.now_s(), "move", tree_.joint_names()[i], std::to_string(steps[i]) + " steps");
      }
      if (!segment) ++r.moves;
      // Watch every frame while anything moves.
      double lost_since = -1, low_since = -1;
      std::string interrupted;  // why the motion was stopped on the way
      while (interrupted.empty() && actuators_.any_moving()) {
        if (emergency_) {
          actuators_.emergency_stop();
          log_.write(actuators_.now_s(), "estop", "", "emergency stop");
          r.time_s = actuators_.now_s() - t0;
          return finish(r, ControlStatus::stopped, "emergency stop");
        }
        if (r.frames >= options_.timeout_frames) {
          halt(r, "timeout while moving");
          r.time_s = actuators_.now_s() - t0;
          return finish(r, ControlStatus::timeout, "no settled measurement within " + std::to_string(options_.timeout_frames) + " frames");
        }
        if (!options_.watch_while_moving) {
          actuators_.wait_s(eyes_.frame_period_s());
          ++r.frames;
          continue;
        }
        const Measurement m = eyes_.watch();
        ++r.frames;
        const double now = actuators_.now_s();
        log_.write(now, "frame", "", std::string(mapping::to_string(m.status)) +
                                         (m.message.empty() ? "" : " (" + m.message + ")") + " " +
                                         joints_text(tree_, m.joints, eyes_.measured_joints()));
        if (m.status == mapping::FrameStatus::tracked) {
          lost_since = low_since = -1;
          continue;
        }
        if (m.status == mapping::FrameStatus::lost) {
          if (lost_since < 0) lost_since = now;
          if (now - lost_since >= options_.max_lost_s - 1e-12) interrupted = "tracking lost while moving: " + m.message;
        } else {
          if (low_since < 0) low_since = now;
          if (now - low_since >= options_.max_low_confidence_s)
            interrupted = "tracking low-confidence for " + format_value(now - low_since) + " s: " + m.message;
        }
      }
      for (const Axis& a : actuators_.axes()) {
        const AxisStatus s = actuators_.status(a.joint);
        if (s.state == MotionState::fault) {
          r.time_s = actuators_.now_s() - t0;
          return finish(r, ControlStatus::stopped, "joint '" + a.joint + "' faulted: " + s.message);
        }
      }
      if (!interrupted.empty()) {
        // Stopped at once; the loop goes on only if still frames at rest are tracked again.
        halt(r, interrupted);
        if (++r.interruptions > options_.max_interruptions) {
          r.time_s = actuators_.now_s() - t0;
          return finish(r, ControlStatus::stopped, interrupted);
        }
        const Measurement m = ring_down_and_measure(r);
        if (emergency_) {
          r.time_s = actuators_.now_s() - t0;
          return finish(r, ControlStatus::stopped, "emergency stop");
        }
        log_.write(actuators_.now_s(), "measure", "", std::string(mapping::to_string(m.status)) + " at rest after the stop" +
                                                     (m.message.empty() ? "" : " (" + m.message + ")") + " " +
                                                     joints_text(tree_, m.joints, eyes_.measured_joints()));
        if (m.status == mapping::FrameStatus::lost) {
          r.time_s = actuators_.now_s() - t0;
          return finish(r, ControlStatus::stopped, interrupted + "; still lost at rest: " + m.message);
        }
        for (int i : closed_) estimate_[i] = m.joints[i];
        for (int i : open_) estimate_[i] = actuators_.counted_value(tree_.joint_names()[i]);
        fused_ = 1;
        continue;
      }
      if (segment) {  // on the way: where the counted steps put it; the camera corrects at the end
        for (int i = 0; i < tree_.dof(); ++i) estimate_[i] += static_cast<double>(steps[i]) * tree_.joint(i).step;
        estimate_ = tree_.wrapped(estimate_);
        fused_ = 0;  // counted over a long way: the next measurement replaces it
        continue;
      }
      // At rest: let it ring down, then map still frames.
      set_phase("settling");
      const Measurement m = ring_down_and_measure(r);
      if (emergency_) {
        r.time_s = actuators_.now_s() - t0;
        return finish(r, ControlStatus::stopped, "emergency stop");
      }
      log_.write(actuators_.now_s(), "measure", "", std::string(mapping::to_string(m.status)) + " (" +
                                                   std::to_string(m.averaged) + " frames averaged)" +
                                                   (m.message.empty() ? "" : " (" + m.message + ")") + " " +
                                                   joints_text(tree_, m.joints, eyes_.measured_joints()));
      if (m.status == mapping::FrameStatus::lost) {
        r.time_s = actuators_.now_s() - t0;
        return finish(r, ControlStatus::stopped, "tracking lost at rest: " + m.message);
      }
      // A small correction moves the stage by about what was commanded: the measurement before it,
      // carried by the steps, and the new one are averaged (the still-frame measurements scatter
      // more than a small correction's error). After a larger move the new measurement alone.
      bool small = true;
      for (int i : closed_) {
        const double travel = std::abs(static_cast<double>(steps[i]) * tree_.joint(i).step);
        small = small && travel <= (tree_.joint(i).type == JointType::Revolute ? options_.fuse_below_deg : options_.fuse_below_mm);
      }
      fused_ = small ? std::min(fused_ + 1, options_.max_fused) : 1;
      for (int i : closed_) {
        const double predicted = estimate_[i] + static_cast<double>(steps[i]) * tree_.joint(i).step;
        double d = m.joints[i] - predicted;
        if (tree_.joint(i).wraps) d = std::remainder(d, 360.0);
        estimate_[i] = predicted + d / fused_;
      }
      estimate_ = tree_.wrapped(estimate_);
      if (fused_ > 1) log_.write(actuators_.now_s(), "estimate", "", std::to_string(fused_) + " measurements: " + joints_text(tree_, estimate_, closed_));
      for (int i : open_) estimate_[i] = actuators_.counted_value(tree_.joint_names()[i]);
      if (r.frames >= options_.timeout_frames) break;
    }
  } catch (const std::exception& e) {
    const std::string why = std::string("actuator error: ") + e.what();
    log_.write(actuators_.now_s(), "error", "", why);
    halt(r, why);
    r.time_s = actuators_.now_s() - t0;
    return finish(r, ControlStatus::stopped, why);
  }
  const Eigen::VectorXd err = error_to(r.goal);
  r.time_s = actuators_.now_s() - t0;
  if (within_tolerance(err)) return finish(r, blocked.empty() ? ControlStatus::reached : ControlStatus::stopped, blocked);
  std::ostringstream why;
  why << "not within tolerance after " << r.moves << " moves and " << r.frames << " frames (error";
  for (int i : closed_) why << " " << tree_.joint_names()[i] << " " << format_value(err[i]);
  why << ")";
  return finish(r, ControlStatus::timeout, blocked.empty() ? why.str() : blocked + "; " + why.str());
}

long long dead_reckon(Actuators& actuators, const Configuration& goal) {
  long long total = 0;
  for (;;) {
    bool any = false;
    for (const Axis& a : actuators.axes()) {
      double delta = goal[a.joint_index] - actuators.counted_value(a.joint);
      if (a.wraps) delta = std::remainder(delta, 360.0);
      const long long cap = a.actuator.max_steps_per_command;
      const long long n = std::max(-cap, std::min(cap, std::llround(delta / a.step)));
      if (n == 0) continue;
      actuators.move_steps(a.joint, n);
      total += std::llabs(n);
      any = true;
    }
    if (!any) return total;
    for (int k = 0; actuators.any_moving(); ++k) {
      if (k > 1000000) throw Error("dead reckoning: the actuators never finished their moves");
      actuators.wait_s(0.001);
    }
    for (const Axis& a : actuators.axes()) {
      const AxisStatus s = actuators.status(a.joint);
      if (s.state == MotionState::fault) throw Error("dead reckoning: joint '" + a.joint + "' faulted: " + s.message);
    }
  }
}

}  // namespace semtwin::control
