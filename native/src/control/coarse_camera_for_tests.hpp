// The simulated camera with coarse renders (2 pixel samples, 1 light and 1 bounce sample, moving
// or not), for the control tests: they are about the loop's decisions and the files it writes,
// and docs/control.md measures the precision. Included by tests only.
#pragma once

#include "control/simulated_camera.hpp"

namespace semtwin::control {

inline SimulatedCameraOptions coarse_camera_for_tests() {
  SimulatedCameraOptions o;
  o.painter.pixel_samples = 2;
  o.painter.light_samples = 1;
  o.painter.bounce_samples = 1;
  o.moving_painter = o.painter;
  return o;
}

}  // namespace semtwin::control
