// A station as the command line, Python and Blender drive it: actuators (the simulated plant or a
// real controller over the text protocol), a camera (the plant's simulated one, or a frame
// source), the closed-loop controller over them and, on the simulated plant, an identical plant
// driven by dead reckoning (counted steps) to every goal, for comparison.
//
//   Station s(setup, home, {.plant = "sim:3"});
//   ControlResult r = s.go_to({{"stage.x", 13.0}});
//   s.truth();  s.open_loop_truth();       // the simulated plants' true configurations
#pragma once

#include <map>
#include <memory>
#include <optional>
#include <string>

#include "control/controller.hpp"
#include "control/simulated_camera.hpp"
#include "control/simulated_plant.hpp"
#include "control/text_protocol.hpp"
#include "live/frame_source.hpp"

namespace semtwin::control {

struct StationOptions {
  std::string plant = "sim";  // sim, sim:SEED, tcp:HOST:PORT, serial:PATH[:BAUD]
  std::string camera;         // real actuators: the frame source (a device, a pipeline); the simulated plant has its own
  ControlOptions control;
  PlantOptions plant_options;  // the seed comes from `plant`
  SimulatedCameraOptions sim_camera;
  TextProtocolOptions protocol;
  bool dead_reckoning = true;
};

// A frame source (live/frame_source.hpp) as the controller's camera.
class SourceGrabber : public FrameGrabber {
 public:
  SourceGrabber(const std::string& spec, double rate_hz);
  GrayImage next_frame() override;  // Error when the stream has ended
  double frame_period_s() const override { return period_s_; }

 private:
  std::unique_ptr<live::FrameSource> source_;
  std::string spec_;
  double period_s_;
};

struct StationResult {
  ControlResult control;
  std::optional<Configuration> truth;      // simulated plant
  std::optional<Configuration> open_loop;  // the dead-reckoning plant, driven to the same goal
  long long open_loop_steps = 0;
};

class Station {
 public:
  Station(const Setup& setup, const Configuration& start, const StationOptions& options = {});
  StationResult go_to(const std::map<std::string, double>& values);
  StationResult go_to(const Configuration& setpoint);

  bool simulated() const { return plant_ != nullptr; }
  Configuration truth() const;            // InvalidInput unless simulated
  Configuration open_loop_truth() const;  // InvalidInput unless simulated with dead reckoning
  SimulatedCamera* simulated_camera() { return sim_camera_.get(); }
  Controller& controller() { return *controller_; }
  Actuators& actuators() { return *actuators_; }

 private:
  StationResult finish(ControlResult r);

  Setup setup_;
  KinematicTree tree_;
  std::unique_ptr<SimulatedPlant> plant_, open_loop_;
  std::unique_ptr<Actuators> real_;
  Actuators* actuators_ = nullptr;
  std::unique_ptr<SimulatedCamera> sim_camera_;
  std::unique_ptr<SourceGrabber> real_camera_;
  std::unique_ptr<Controller> controller_;
};

}  // namespace semtwin::control
