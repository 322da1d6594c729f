#include "control/camera_measurement.hpp"

#include <gtest/gtest.h>

#include "control/coarse_camera_for_tests.hpp"
#include "control/simulated_camera.hpp"
#include "control/simulated_plant.hpp"
#include "setup/setup.hpp"

namespace semtwin::control {
namespace {

const std::string kMotorised = std::string(SEMTWIN_SOURCE_DIR) + "/scenes/hitachi_s4500_motorised.json";

// Single noisy frames while the stage moves would learn a response exponent of their own (noise
// through the linearising curve reads as a steeper one) and move later stills along the line of
// sight away from the registration's: the registration's response is held instead.
TEST(CameraMeasurement, LaterStillsAreMappedWithTheRegistrationsResponse) {
  const semtwin::Setup setup = load_setup(kMotorised);
  const KinematicTree tree(setup);
  const Configuration start = tree.home();
  SimulatedPlant plant(setup, start);
  const SimulatedCameraOptions camera_options = coarse_camera_for_tests();
  SimulatedCamera camera(setup, plant, camera_options);
  MeasurementOptions o;
  o.register_frames = 8;
  o.renderer.pixel_samples = 3;
  CameraMeasurement eyes(setup, camera, start, o);
  const double registered = eyes.response_exponent();
  EXPECT_NE(registered, 1.0);  // fitted on the registration's still, not the starting guess
  for (int k = 0; k < 12; ++k) ASSERT_NE(eyes.watch().status, mapping::FrameStatus::lost) << k;
  EXPECT_DOUBLE_EQ(eyes.response_exponent(), registered);
  const Measurement still = eyes.settled(8);
  ASSERT_NE(still.status, mapping::FrameStatus::lost) << still.message;
  EXPECT_DOUBLE_EQ(eyes.response_exponent(), registered);
}

}  // namespace
}  // namespace semtwin::control
