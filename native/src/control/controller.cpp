#include "control/controller.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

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

// Each joint's 1 sigma, over `joints`.
std::string sigma_text(const KinematicTree& tree, const Eigen::VectorXd& sigma, const std::vector<int>& joints) {
  std::ostringstream s;
  for (std::size_t k = 0; k < joints.size(); ++k)
    s << (k ? " " : "") << tree.joint_names()[joints[k]] << "=" << format_value(sigma[static_cast<Eigen::Index>(k)]);
  return s.str();
}

// What the estimator has learnt of each drive: its travel error forwards and backwards (a fraction)
// and half its dead band (the joint's units), over `joints`.
std::string drives_text(const KinematicTree& tree, const StepCameraEstimate& e, const std::vector<int>& joints) {
  std::ostringstream s;
  for (std::size_t k = 0; k < joints.size(); ++k) {
    const Eigen::Index i = static_cast<Eigen::Index>(k);
    s << (k ? " " : "") << tree.joint_names()[joints[k]] << "=" << format_value(e.travel_error_forward()[i]) << "/"
      << format_value(e.travel_error_backward()[i]) << "/" << format_value(e.reversal()[i]);
  }
  return s.str();
}

// What the drive's datasheet figures in the set-up say of its counted steps' error
// (control/step_camera_estimate.hpp). A stepper's travel error is its lead screw's pitch, the
// same both ways; a stick-slip channel's steps differ by direction and also from move to move
// (load, wear), so its travel error counts both as systematic and as random.
DriveErrorModel drive_error_model(const Actuator& a, double step) {
  DriveErrorModel d;
  d.travel_error = a.travel_error;
  d.same_both_ways = a.drive == DriveType::Stepper;
  d.random_travel_error = a.drive == DriveType::Stepper ? 0.0 : a.travel_error;
  d.reversal = 0.5 * a.reversal_error_steps * step;  // a long move leaves the carriage this far behind
  d.reversal_sigma = 0.5 * d.reversal;               // a datasheet's backlash is a typical figure
  d.drift_per_s = a.drift_per_s;
  return d;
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
      !(options.segment_deg > 0) || !(options.depth_bias_sigma_mm > 0))
    throw InvalidInput("Controller: tolerances, drifts, moves, frame counts must be positive; delays, clearance and "
                       "tracking-loss times not negative");
  estimate_ = last_setpoint_ = tree_.validated(start);
  axis_of_.assign(static_cast<std::size_t>(tree_.dof()), -1);
  for (std::size_t k = 0; k < actuators_.axes().size(); ++k) axis_of_[actuators_.axes()[k].joint_index] = static_cast<int>(k);
  const std::vector<int>& seen = eyes_.measured_joints();
  for (const Axis& a : actuators_.axes()) {
    const bool measured = std::find(seen.begin(), seen.end(), a.joint_index) != seen.end();
    (measured ? closed_ : open_).push_back(a.joint_index);
  }
  // Known at the start (homed) to within a step.
  const Eigen::Index n = static_cast<Eigen::Index>(closed_.size());
  Eigen::VectorXd q(n), variance(n);
  std::vector<bool> wraps;
  std::vector<DriveErrorModel> drives;
  for (Eigen::Index k = 0; k < n; ++k) {
    const int i = closed_[static_cast<std::size_t>(k)];
    const Joint& j = tree_.joint(i);
    q[k] = estimate_[i];
    variance[k] = j.step * j.step;
    wraps.push_back(j.wraps);
    drives.push_back(drive_error_model(actuators_.axes()[static_cast<std::size_t>(axis_of_[i])].actuator, j.step));
  }
  estimator_.emplace(q, variance, wraps, drives, options_.depth_bias_sigma_mm, actuators_.now_s());
  std::vector<bool> prismatic;
  for (int i : closed_) prismatic.push_back(tree_.joint(i).type == JointType::Prismatic);
  closed_prismatic_ = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(closed_.size()));
  for (std::size_t k = 0; k < prismatic.size(); ++k)
    if (prismatic[k]) closed_prismatic_[static_cast<Eigen::Index>(k)] = 1;
  bias_direction_.emplace(prismatic, options_.depth_bias_sigma_mm * options_.depth_bias_sigma_mm);
  across_noise_.emplace(prismatic, options_.camera_across_floor_mm);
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

Measurement Controller::measure_at_rest(ControlResult& r) {
  const Measurement m = ring_down_and_measure(r);
  if (emergency_ || m.status != mapping::FrameStatus::lost) return m;
  log_.write(actuators_.now_s(), "measure", "", "lost at rest (" + m.message + "): measuring again, the mapping restarted at the estimate");
  eyes_.reacquire_at(estimate_);
  return ring_down_and_measure(r);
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
  if (const std::optional<std::string> why = refusal(setpoint_in, r)) return finish(r, ControlStatus::refused, *why);
  MotionOptions mo;
  mo.clearance_mm = options_.clearance_mm;
  const std::string blocked = plan_goal(r, mo);
  estimator_->let_depth_bias_change();  // a new pose: the depth bias there is not known
  const auto end = [&](const Ending& e) {
    r.time_s = actuators_.now_s() - t0;
    return finish(r, e.status, e.reason);
  };
  try {
    for (r.moves = 0; r.moves < options_.max_moves;) {
      const Eigen::VectorXd err = error_to(r.goal);
      {
        std::lock_guard<std::mutex> lock(state_mutex_);
        state_.error = err;
        state_.estimate = estimate_;
      }
      if (within_tolerance(err)) return end({blocked.empty() ? ControlStatus::reached : ControlStatus::stopped, blocked});
      if (emergency_) {
        actuators_.emergency_stop();
        return end({ControlStatus::stopped, "emergency stop"});
      }
      bool segment = false;
      Steps steps = bounded_steps(err, segment);
      const MotionLimit check = limited(steps, mo);
      if (std::all_of(steps.begin(), steps.end(), [](long long n) { return n == 0; })) {
        const std::string why = !check.reached && check.stopped_a >= 0
                                    ? "no collision-free step left: " + pair_names(check.stopped_a, check.stopped_b)
                                    : "the remaining error is below one step";
        return end({blocked.empty() ? ControlStatus::timeout : ControlStatus::stopped, blocked.empty() ? why : blocked});
      }
      follow_reference(steps);
      const Steps counted_before = counted_steps();
      command(steps, r);
      if (!segment) ++r.moves;
      std::string interrupted;  // why the motion was stopped on the way
      if (const std::optional<Ending> e = watch_motion(r, interrupted)) return end(*e);
      if (const std::optional<Ending> e = axis_fault()) return end(*e);
      if (!interrupted.empty()) {
        if (const std::optional<Ending> e = recover(r, interrupted, counted_before)) return end(*e);
        continue;
      }
      if (segment) {  // on the way: where the counted steps put the stage; the camera corrects at the end
        carry(steps);
        continue;
      }
      if (const std::optional<Ending> e = settle(r, steps)) return end(*e);
      if (r.frames >= options_.timeout_frames) break;
    }
  } catch (const std::exception& e) {
    const std::string why = std::string("actuator error: ") + e.what();
    log_.write(actuators_.now_s(), "error", "", why);
    halt(r, why);
    return end({ControlStatus::stopped, why});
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

std::optional<std::string> Controller::refusal(const Configuration& setpoint_in, ControlResult& r) {
  if (emergency_) return std::string("emergency stop engaged (reset it first)");
  if (const std::string lost = log_.file_error(); !lost.empty()) return lost + ": no move without the log";
  if (setpoint_in.size() != tree_.dof())
    return "a set-point of " + std::to_string(setpoint_in.size()) + " values for " + std::to_string(tree_.dof()) +
           " joints";
  try {
    r.setpoint = tree_.validated(setpoint_in);
  } catch (const InvalidInput& e) {
    return std::string(e.what());
  }
  const Configuration& sp = r.setpoint;
  for (int i = 0; i < tree_.dof(); ++i)
    if (axis_of_[i] < 0 && std::abs(std::remainder(sp[i] - estimate_[i], tree_.joint(i).wraps ? 360.0 : 1e300)) > 0.5 * tree_.joint(i).step)
      return "joint '" + tree_.joint_names()[i] + "' is not actuated: it moves by hand only";
  last_setpoint_ = sp;
  const CollisionWorld::State at_setpoint = world_.pose(sp);
  const std::vector<PairDistance> hits = world_.colliding_pairs(at_setpoint);
  if (!hits.empty()) return "the set-point is in collision: " + pair_names(hits.front().a, hits.front().b);
  return std::nullopt;
}

std::string Controller::plan_goal(ControlResult& r, const MotionOptions& mo) {
  const MotionLimit plan = limit_motion(world_, estimate_, r.setpoint, mo);
  r.goal = plan.reached ? r.setpoint : plan.q;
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
  std::lock_guard<std::mutex> lock(state_mutex_);
  state_.goal = r.goal;
  return blocked;
}

Controller::Steps Controller::bounded_steps(const Eigen::VectorXd& err, bool& segment) const {
  // What each joint outside its tolerance should move by.
  Eigen::VectorXd move = Eigen::VectorXd::Zero(tree_.dof());
  for (const std::vector<int>* set : {&closed_, &open_})
    for (int i : *set) {
      const double tol = set == &open_ ? 0.5 * actuators_.axes()[axis_of_[i]].step
                         : tree_.joint(i).type == JointType::Revolute ? options_.tolerance_deg
                                                                     : options_.tolerance_mm;
      if (std::abs(err[i]) > tol) move[i] = err[i];
    }
  // A long way goes in segments the camera can follow (each within the reach of the reference
  // rendered at its end), on one straight line; only the last one is settled and measured.
  double scale = 1.0;
  for (int i : closed_) {
    const double limit = tree_.joint(i).type == JointType::Revolute ? options_.segment_deg : options_.segment_mm;
    if (std::abs(move[i]) > limit) scale = std::min(scale, limit / std::abs(move[i]));
  }
  segment = scale < 1.0;
  // Closed-loop joints move by the drives' learnt model: a reversal takes up the dead band first
  // (whole, in the first segment), the travel error is taken out.
  Eigen::VectorXd change(static_cast<Eigen::Index>(closed_.size()));
  for (std::size_t k = 0; k < closed_.size(); ++k) change[static_cast<Eigen::Index>(k)] = scale * move[closed_[k]];
  const Eigen::VectorXd travel = estimator_->travel_for(change);
  for (std::size_t k = 0; k < closed_.size(); ++k) move[closed_[k]] = travel[static_cast<Eigen::Index>(k)];
  Steps steps(static_cast<std::size_t>(tree_.dof()), 0);
  for (const std::vector<int>* set : {&closed_, &open_})
    for (int i : *set) {
      const Axis& a = actuators_.axes()[axis_of_[i]];
      const long long cap = a.actuator.max_steps_per_command;
      steps[i] = std::max(-cap, std::min(cap, std::llround(move[i] / a.step)));
    }
  return steps;
}

Configuration Controller::commanded_end(const Steps& steps) const {
  Configuration end = estimate_;
  for (int i = 0; i < tree_.dof(); ++i) end[i] += static_cast<double>(steps[i]) * tree_.joint(i).step;
  return tree_.wrapped(end);
}

MotionLimit Controller::limited(Steps& steps, const MotionOptions& mo) {
  Configuration target = commanded_end(steps);
  for (int i = 0; i < tree_.dof(); ++i)
    if (!tree_.joint(i).wraps) target[i] = std::min(tree_.joint(i).upper, std::max(tree_.joint(i).lower, target[i]));
  const MotionLimit check = limit_motion(world_, estimate_, target, mo);
  if (!check.reached) {
    for (long long& n : steps) n = static_cast<long long>(std::trunc(static_cast<double>(n) * check.fraction));
    log_.write(actuators_.now_s(), "limit", "",
               "command shortened to " + format_value(100.0 * check.fraction) + " %" +
                   (check.stopped_a >= 0 ? " by " + pair_names(check.stopped_a, check.stopped_b) : ""));
  }
  return check;
}

void Controller::follow_reference(const Steps& steps) {
  const Configuration end = commanded_end(steps);
  double far_mm = 0, far_deg = 0;
  for (int i : eyes_.measured_joints()) {
    double d = std::abs(end[i] - eyes_.reference_configuration()[i]);
    if (tree_.joint(i).wraps) d = std::abs(std::remainder(d, 360.0));
    double& far = tree_.joint(i).type == JointType::Revolute ? far_deg : far_mm;
    far = std::max(far, d);
  }
  if (far_mm > options_.reference_drift_mm || far_deg > options_.reference_drift_deg) {
    eyes_.set_reference(tree_.quantised(end));
    log_.write(actuators_.now_s(), "reference", "", joints_text(tree_, eyes_.reference_configuration(), eyes_.measured_joints()));
  }
}

void Controller::command(const Steps& steps, ControlResult& r) {
  set_phase("moving");
  for (int i = 0; i < tree_.dof(); ++i) {
    if (steps[i] == 0) continue;
    actuators_.move_steps(tree_.joint_names()[i], steps[i]);
    r.steps += std::llabs(steps[i]);
    log_.write(actuators_.now_s(), "move", tree_.joint_names()[i], std::to_string(steps[i]) + " steps");
  }
}

std::optional<Controller::Ending> Controller::watch_motion(ControlResult& r, std::string& interrupted) {
  double lost_since = -1, low_since = -1;
  while (interrupted.empty() && actuators_.any_moving()) {
    if (emergency_) {
      actuators_.emergency_stop();
      log_.write(actuators_.now_s(), "estop", "", "emergency stop");
      return Ending{ControlStatus::stopped, "emergency stop"};
    }
    if (r.frames >= options_.timeout_frames) {
      halt(r, "timeout while moving");
      return Ending{ControlStatus::timeout,
                    "no settled measurement within " + std::to_string(options_.timeout_frames) + " frames"};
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
  return std::nullopt;
}

std::optional<Controller::Ending> Controller::axis_fault() {
  for (const Axis& a : actuators_.axes()) {
    const AxisStatus s = actuators_.status(a.joint);
    if (s.state == MotionState::fault)
      return Ending{ControlStatus::stopped, "joint '" + a.joint + "' faulted: " + s.message};
  }
  return std::nullopt;
}

Controller::Steps Controller::counted_steps() {
  Steps n(static_cast<std::size_t>(tree_.dof()), 0);
  for (const Axis& a : actuators_.axes()) n[static_cast<std::size_t>(a.joint_index)] = actuators_.status(a.joint).counted_steps;
  return n;
}

std::optional<Controller::Ending> Controller::recover(ControlResult& r, const std::string& interrupted,
                                                      const Steps& counted_before) {
  halt(r, interrupted);
  // The drivers counted the steps done before the stop: the estimate is carried by those, then
  // weighed against the camera as after any move (not replaced by the camera: that would throw
  // away what the steps know of the depth).
  Steps done = counted_steps();
  for (std::size_t i = 0; i < done.size(); ++i) done[i] -= counted_before[i];
  carry(done);
  if (++r.interruptions > options_.max_interruptions) return Ending{ControlStatus::stopped, interrupted};
  const Measurement m = measure_at_rest(r);
  if (emergency_) return Ending{ControlStatus::stopped, "emergency stop"};
  log_.write(actuators_.now_s(), "measure", "", std::string(mapping::to_string(m.status)) + " at rest after the stop" +
                                               (m.message.empty() ? "" : " (" + m.message + ")") + " " +
                                               joints_text(tree_, m.joints, eyes_.measured_joints()));
  if (m.status == mapping::FrameStatus::lost)
    return Ending{ControlStatus::stopped, interrupted + "; still lost at rest: " + m.message};
  fuse(m);
  return std::nullopt;
}

std::optional<Controller::Ending> Controller::settle(ControlResult& r, const Steps& steps) {
  set_phase("settling");
  carry(steps);
  const Measurement m = measure_at_rest(r);
  if (emergency_) return Ending{ControlStatus::stopped, "emergency stop"};
  log_.write(actuators_.now_s(), "measure", "", std::string(mapping::to_string(m.status)) + " (" +
                                               std::to_string(m.averaged) + " frames averaged)" +
                                               (m.message.empty() ? "" : " (" + m.message + ")") + " " +
                                               joints_text(tree_, m.joints, eyes_.measured_joints()));
  if (m.status == mapping::FrameStatus::lost) return Ending{ControlStatus::stopped, "tracking lost at rest: " + m.message};
  fuse(m);
  return std::nullopt;
}

void Controller::carry(const Steps& steps) {
  Eigen::VectorXd travel = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(closed_.size()));
  for (std::size_t k = 0; k < closed_.size(); ++k)
    travel[static_cast<Eigen::Index>(k)] = static_cast<double>(steps[closed_[k]]) * tree_.joint(closed_[k]).step;
  estimator_->advance_to(actuators_.now_s());
  estimator_->carry(travel);
  take_estimate();  // with what the drives' learnt errors make of the travel
}

namespace {

// What a measurement says of the joints `closed` (in that order): its noise covariance and the
// joints' change for 1 mm of the mapping's depth bias. nullopt if the mapping did not say (lost,
// or no covariance). The noise is the mapping's whole covariance; DepthBiasDirection::aimed_noise
// keeps the translations' couplings and drops those of a translation with a rotation.
struct CameraTerms {
  Eigen::MatrixXd noise;
  Eigen::VectorXd depth_direction;
};
std::optional<CameraTerms> camera_terms(const Measurement& m, const std::vector<int>& measured,
                                        const std::vector<int>& closed) {
  const Eigen::Index seen = static_cast<Eigen::Index>(measured.size());
  if (m.covariance.rows() != seen || m.depth_direction.size() != seen) return std::nullopt;
  const Eigen::Index n = static_cast<Eigen::Index>(closed.size());
  CameraTerms t{Eigen::MatrixXd::Zero(n, n), Eigen::VectorXd(n)};
  const auto index_in_measured = [&](int joint) {
    return static_cast<Eigen::Index>(std::find(measured.begin(), measured.end(), joint) - measured.begin());
  };
  for (Eigen::Index a = 0; a < n; ++a) {
    const int ja = closed[static_cast<std::size_t>(a)];
    t.depth_direction[a] = m.depth_direction[index_in_measured(ja)];
    for (Eigen::Index b = 0; b < n; ++b)
      t.noise(a, b) = m.covariance(index_in_measured(ja), index_in_measured(closed[static_cast<std::size_t>(b)]));
  }
  return t;
}

}  // namespace

// A measurement at rest weighed against the counted steps (control/step_camera_estimate.hpp).
void Controller::fuse(const Measurement& m) {
  const auto terms = camera_terms(m, eyes_.measured_joints(), closed_);
  if (!terms) {  // the camera did not say how sure it is: it is taken as it is
    restart_from(m);
    return;
  }
  estimator_->advance_to(actuators_.now_s());
  const Eigen::VectorXd z = measured_closed(m);
  const Eigen::VectorXd along = bias_direction_->direction(terms->depth_direction);
  Eigen::VectorXd disagreement = z - estimator_->joints();
  for (std::size_t k = 0; k < closed_.size(); ++k)
    if (tree_.joint(closed_[k]).wraps)
      disagreement[static_cast<Eigen::Index>(k)] = std::remainder(disagreement[static_cast<Eigen::Index>(k)], 360.0);
  bias_direction_->add(disagreement, terms->depth_direction);
  const Eigen::MatrixXd aimed = bias_direction_->aimed_noise(terms->noise, along);
  const Eigen::MatrixXd noise = across_noise_->scaled(aimed, along);
  across_noise_->add(disagreement, aimed, along);
  // The camera's translations read deeper than its rotations say by an offset the same at every
  // pose (median +22 and +33 um on two benchmark runs): with b alone the rotations set b and that
  // offset went into the joints along the line of sight, up to 12 um by the 50th set-point.
  estimator_->fuse(z, noise, along, along.cwiseProduct(closed_prismatic_));
  take_estimate();
  log_.write(actuators_.now_s(), "estimate", "",
             "camera and steps weighed: " + joints_text(tree_, estimate_, closed_) + " (1 sigma " +
                 sigma_text(tree_, estimator_->sigma(), closed_) + "); depth bias " +
                 format_value(estimator_->depth_bias_mm()) + " mm (1 sigma " +
                 format_value(estimator_->depth_bias_sigma_mm()) + ") along " + sigma_text(tree_, along, closed_) +
                 "; its translations' depth offset " + format_value(estimator_->depth_offset_mm()) + " mm" +
                 "; the camera's 1 sigma (across its line of sight " + format_value(std::sqrt(across_noise_->scale())) +
                 " of the mapping's) " +
                 sigma_text(tree_, noise.diagonal().cwiseSqrt(), closed_) +
                 "; the drives' travel error forwards/backwards and half dead band " +
                 drives_text(tree_, *estimator_, closed_));
}

// The mapping could not say how sure it is: ten tolerances, so that the next measurement counts.
void Controller::restart_from(const Measurement& m) {
  Eigen::VectorXd sigma(closed_.size());
  for (std::size_t k = 0; k < closed_.size(); ++k)
    sigma[static_cast<Eigen::Index>(k)] =
        10 * (tree_.joint(closed_[k]).type == JointType::Revolute ? options_.tolerance_deg : options_.tolerance_mm);
  estimator_->restart(measured_closed(m), sigma);
  take_estimate();
}

Eigen::VectorXd Controller::measured_closed(const Measurement& m) const {
  Eigen::VectorXd z(closed_.size());
  for (std::size_t k = 0; k < closed_.size(); ++k) z[static_cast<Eigen::Index>(k)] = m.joints[closed_[k]];
  return z;
}

void Controller::take_estimate() {
  for (std::size_t k = 0; k < closed_.size(); ++k) estimate_[closed_[k]] = estimator_->joints()[static_cast<Eigen::Index>(k)];
  estimate_ = tree_.wrapped(estimate_);
  for (int i : open_) estimate_[i] = actuators_.counted_value(tree_.joint_names()[i]);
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
