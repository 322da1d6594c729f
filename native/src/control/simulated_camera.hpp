// The simulated station's IR camera: each frame is the plant's true configuration rendered by the
// twin's native renderer (other settings than the controller's references, as a different
// painter) and passed through the camera model (blur, noise, line jitter, response), one frame
// period of simulated time apart. The controller sees only these frames, as on a real station.
#pragma once

#include <limits>
#include <optional>

#include "control/simulated_plant.hpp"
#include "image/gray_image.hpp"
#include "render/ir_renderer.hpp"
#include "sensor/ir_camera_model.hpp"

namespace semtwin::control {

// Where the controller's frames come from: a camera delivering one frame per period.
class FrameGrabber {
 public:
  virtual ~FrameGrabber() = default;
  virtual GrayImage next_frame() = 0;  // the next frame (waits one frame period)
  virtual double frame_period_s() const = 0;
};

struct SimulatedCameraOptions {
  // The painter: coarser sampling than the references (as trajectories.py's), so the frames are
  // not the references' own renders.
  render::IrRenderOptions painter = [] {
    render::IrRenderOptions o;
    o.pixel_samples = 3;
    o.light_samples = 2;
    o.bounce_samples = 2;
    o.threads = 2;
    return o;
  }();
  // Frames taken while the plant moves may come from a cheaper painter (a simulation's economy;
  // tests use it). The default is the painter's own: coarser ones lose the marker more often.
  render::IrRenderOptions moving_painter = painter;
  IrCameraModel camera = [] {
    IrCameraModel m;
    m.vignetting = 0.2;
    return m;
  }();
  double margin_px = 90;  // the rendered box around the marker: the background around it shows
  // A truth closer than this to the last render's (every prismatic joint in mm, revolute in
  // degrees) is the same image: far below what the camera resolves (1e-4 mm is 1e-3 px at 100 mm;
  // 2e-3 deg turns the marker's corners by 0.25 um), so still frames share one render.
  double rerender_below_mm = 1e-4;
  double rerender_below_deg = 2e-3;
  double frame_rate_hz = 0;  // 0: the set-up's camera rate
};

class SimulatedCamera : public FrameGrabber {
 public:
  SimulatedCamera(const Setup& setup, SimulatedPlant& plant, const SimulatedCameraOptions& options = {});

  GrayImage next_frame() override;
  double frame_period_s() const override { return period_s_; }

  // From simulated time t on, something covers the marker (an operator's hand, a cable): the
  // frames show a flat grey patch over it. Infinity (the default): never.
  void cover_marker_from(double t_s) { cover_from_s_ = t_s; }
  int frames() const { return frames_; }
  int renders() const { return renders_; }

 private:
  SimulatedPlant& plant_;
  SimulatedCameraOptions options_;
  render::IrRenderer painter_, moving_painter_;
  std::optional<Configuration> previous_q_;  // the truth at the last frame
  double period_s_ = 0.02;
  double cover_from_s_ = std::numeric_limits<double>::infinity();
  std::optional<Configuration> rendered_q_;
  cv::Mat linear_;  // the last render, linear radiance, full frame
  bool rendered_moving_ = false;
  int frames_ = 0, renders_ = 0;
};

}  // namespace semtwin::control
