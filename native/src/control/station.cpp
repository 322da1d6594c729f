#include "control/station.hpp"

#include "core/error.hpp"

namespace semtwin::control {

SourceGrabber::SourceGrabber(const std::string& spec, double rate_hz)
    : source_(live::open_frame_source(spec)), spec_(spec), period_s_(1.0 / rate_hz) {}

GrayImage SourceGrabber::next_frame() {
  for (;;) {
    std::optional<live::CapturedFrame> f = source_->next();
    if (!f) throw Error("camera '" + spec_ + "': the stream ended" +
                        (source_->end_reason().empty() ? "" : " (" + source_->end_reason() + ")"));
    if (!f->image.empty()) return std::move(f->image);
  }
}

Station::Station(const Setup& setup, const Configuration& start, const StationOptions& options)
    : setup_(setup), tree_(setup_) {
  const Configuration q0 = tree_.validated(start);
  if (options.plant == "sim" || options.plant.rfind("sim:", 0) == 0) {
    PlantOptions po = options.plant_options;
    po.seed = parse_plant_spec(options.plant).seed;
    plant_ = std::make_unique<SimulatedPlant>(setup_, q0, po);
    if (options.dead_reckoning) open_loop_ = std::make_unique<SimulatedPlant>(setup_, q0, po);
    sim_camera_ = std::make_unique<SimulatedCamera>(setup_, *plant_, options.sim_camera);
    actuators_ = plant_.get();
    controller_ = std::make_unique<Controller>(setup_, *plant_, *sim_camera_, q0, options.control);
    return;
  }
  if (options.plant.rfind("tcp:", 0) == 0 || options.plant.rfind("serial:", 0) == 0) {
    if (options.camera.empty())
      throw InvalidInput("--plant " + options.plant + ": a real station needs its camera (--camera SOURCE)");
    real_ = std::make_unique<TextProtocolActuators>(setup_, options.plant, options.protocol);
    actuators_ = real_.get();
    real_camera_ = std::make_unique<SourceGrabber>(options.camera, setup_.camera.frame_rate_hz);
    controller_ = std::make_unique<Controller>(setup_, *real_, *real_camera_, q0, options.control);
    return;
  }
  throw InvalidInput("--plant '" + options.plant + "': expected sim, sim:SEED, tcp:HOST:PORT or serial:PATH[:BAUD]");
}

Configuration Station::truth() const {
  if (!plant_) throw InvalidInput("the station is not simulated: its true configuration is unknown");
  return plant_->truth();
}

Configuration Station::open_loop_truth() const {
  if (!open_loop_) throw InvalidInput("the station has no dead-reckoning plant (simulated only)");
  return open_loop_->truth();
}

StationResult Station::go_to(const std::map<std::string, double>& values) {
  return finish(controller_->go_to(values));
}

StationResult Station::go_to(const Configuration& setpoint) { return finish(controller_->go_to(setpoint)); }

StationResult Station::finish(ControlResult r) {
  StationResult out;
  if (plant_) out.truth = plant_->truth();
  if (open_loop_) {
    // The same goal, by counted steps only (nothing to drive when the set-point was refused).
    if (r.status != ControlStatus::refused && r.goal.size() == tree_.dof()) out.open_loop_steps = dead_reckon(*open_loop_, r.goal);
    // Its clock kept with the closed loop's, so that it drifts as long (counting steps is quick).
    if (plant_->now_s() > open_loop_->now_s()) open_loop_->wait_s(plant_->now_s() - open_loop_->now_s());
    out.open_loop = open_loop_->truth();
  }
  out.control = std::move(r);
  return out;
}

}  // namespace semtwin::control
