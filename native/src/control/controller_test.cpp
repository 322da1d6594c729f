#include "control/controller.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "control/coarse_camera_for_tests.hpp"
#include "control/simulated_camera.hpp"
#include "control/simulated_plant.hpp"
#include "core/error.hpp"
#include "core/scratch_dir.hpp"
#include "setup/json_reader.hpp"

namespace semtwin::control {
namespace {

const std::string kMotorised = std::string(SEMTWIN_SOURCE_DIR) + "/scenes/hitachi_s4500_motorised.json";

// The motorised set-up with a pin fixed to the chamber beside the marker's plate, level with it,
// 40 degrees round from its +x edge's middle and 1.8 mm off its edge: turning the stage back by
// about 2 degrees brings the plate's corner into it, while a quarter turn back (the square plate
// the same again) is free.
semtwin::Setup setup_with_pin() {
  std::ifstream in(kMotorised);
  nlohmann::json doc = nlohmann::json::parse(in);
  doc["bodies"].push_back({{"name", "pin"}, {"role", "obstacle"},
                           {"shapes", {{{"type", "cylinder"}, {"radius", 0.2}, {"height", 1.0}, {"origin", {{"xyz", {5.362, 4.5, -16.0}}}}}}}});
  doc["joints"].push_back({{"name", "chamber.pin"}, {"type", "fixed"}, {"parent", "chamber"}, {"child", "pin"}, {"origin", nlohmann::json::object()}});
  semtwin::Setup s = parse_setup(doc.dump(), std::string(SEMTWIN_SOURCE_DIR) + "/scenes", "motorised+pin");
  for (Actuator& a : s.actuators) {
    a.steps_per_s *= 5;
    a.max_steps_per_command *= 4;
  }
  return s;
}

// References coarser than the defaults, as the camera's frames (coarse_camera_for_tests): these
// tests are about the loop's decisions, docs/control.md measures its precision.
ControlOptions options(const std::string& log) {
  ControlOptions o;
  o.log_path = log;
  // Loose: these tests are about the loop's decisions, on coarse renders (docs/control.md
  // measures its precision).
  o.tolerance_mm = 0.2;
  o.tolerance_deg = 0.3;
  o.max_moves = 2;
  o.settle_frames = 4;
  o.measurement.register_frames = 4;
  o.measurement.renderer.pixel_samples = 3;
  o.measurement.renderer.bounce_samples = 2;
  o.measurement.renderer.threads = 2;
  return o;
}

std::string temp_path(const std::string& name) {
  return (scratch_dir("semtwin_control_test") .concat("_" + name)).string();
}

TEST(Controller, StopsAtTheLimitersConfigurationAndNamesThePair) {
  const semtwin::Setup setup = setup_with_pin();
  const KinematicTree tree(setup);
  const Configuration start = tree.home();
  SimulatedPlant plant(setup, start);
  SimulatedCamera camera(setup, plant, coarse_camera_for_tests());
  const std::string log = temp_path("obstacle.log");
  Controller c(setup, plant, camera, start, options(log));
  const int rz = tree.joint_index("stage.rz");
  Configuration sp = start;
  sp[rz] = 270;  // free there, but the short way round is through the pin
  const ControlResult r = c.go_to(sp);
  EXPECT_EQ(r.status, ControlStatus::stopped) << r.reason;
  EXPECT_NE(r.reason.find("blocked by"), std::string::npos) << r.reason;
  EXPECT_NE(r.reason.find("pin"), std::string::npos) << r.reason;
  EXPECT_NE(r.reason.find("marker"), std::string::npos) << r.reason;
  EXPECT_TRUE((r.blocked_a == "pin" && r.blocked_b == "marker") || (r.blocked_a == "marker" && r.blocked_b == "pin"))
      << r.blocked_a << " / " << r.blocked_b;
  // Stopped at the limiter's configuration, short of the set-point; the plant never in collision.
  const double goal_rz = r.goal[rz];
  EXPECT_GT(goal_rz, 357.0);
  EXPECT_LT(goal_rz, 359.5);
  EXPECT_NEAR(plant.truth()[rz], goal_rz, 0.4) << "measured " << r.measured[rz];
  EXPECT_TRUE(c.world().colliding_pairs(c.world().pose(plant.truth())).empty());
  EXPECT_GT(r.steps, 0);
  EXPECT_GT(r.frames, 0);

  // Refused, with the reason: outside the limits, in collision, a joint moved by hand only.
  Configuration out = start;
  out[tree.joint_index("stage.x")] = 30;
  ControlResult bad = c.go_to(out);
  EXPECT_EQ(bad.status, ControlStatus::refused);
  EXPECT_NE(bad.reason.find("stage.x"), std::string::npos) << bad.reason;
  Configuration crash = c.estimate();
  crash[rz] = 355;  // the plate's corner through the pin
  bad = c.go_to(crash);
  EXPECT_EQ(bad.status, ControlStatus::refused);
  EXPECT_NE(bad.reason.find("in collision"), std::string::npos) << bad.reason;
  EXPECT_EQ(bad.steps, 0);

  // Every command and measurement is in the log, with both clocks.
  std::ifstream in(log);
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_NE(text.str().find("\tmove\tstage.rz\t"), std::string::npos);
  EXPECT_NE(text.str().find("\tmeasure\t-\t"), std::string::npos);
  EXPECT_NE(text.str().find("\tplan\t-\tblocked by"), std::string::npos);
  EXPECT_NE(text.str().find("\tresult\t-\trefused"), std::string::npos);

  // The emergency stop: refused until reset, nothing moves.
  const long long taken = plant.true_steps_taken();
  c.emergency_stop();
  bad = c.go_to(std::map<std::string, double>{{"stage.x", 13.0}});
  EXPECT_EQ(bad.status, ControlStatus::refused);
  EXPECT_NE(bad.reason.find("emergency"), std::string::npos) << bad.reason;
  EXPECT_EQ(plant.true_steps_taken(), taken);
  c.reset_emergency();
  EXPECT_FALSE(c.emergency());
}

TEST(Controller, StopsWithinOneFrameWhenTheMarkerIsCovered) {
  const semtwin::Setup setup = setup_with_pin();
  const KinematicTree tree(setup);
  const Configuration start = tree.home();
  SimulatedPlant plant(setup, start);
  SimulatedCamera camera(setup, plant, coarse_camera_for_tests());
  ControlOptions o = options(temp_path("covered.log"));
  Controller c(setup, plant, camera, start, o);
  Configuration sp = start;
  sp[tree.joint_index("stage.x")] -= 1.5;  // away from the pin; 3000 steps at 20000 steps/s: 0.15 s, 7 frames
  // The first reference of the move is rendered before the steps go out; cover the marker a few
  // frames into the motion.
  const double cover_at = plant.now_s() + 0.065;
  camera.cover_marker_from(cover_at);
  const ControlResult r = c.go_to(sp);
  ASSERT_EQ(r.status, ControlStatus::stopped) << r.reason;
  EXPECT_NE(r.reason.find("tracking lost"), std::string::npos) << r.reason;
  // The first frame taken after the cover was lost; the last step came within one frame period of it.
  double first_lost = -1;
  for (const std::string& line : c.log().tail(200)) {
    std::istringstream fields(line);
    std::string wall, clock, kind, joint, detail;
    std::getline(fields, wall, '\t');
    std::getline(fields, clock, '\t');
    std::getline(fields, kind, '\t');
    std::getline(fields, joint, '\t');
    std::getline(fields, detail);
    if (kind == "frame" && detail.rfind("lost", 0) == 0) {
      first_lost = std::stod(clock);
      break;
    }
  }
  ASSERT_GE(first_lost, cover_at);
  EXPECT_LE(first_lost, cover_at + camera.frame_period_s() + 1e-9);
  EXPECT_GT(plant.last_step_s(), cover_at - 0.02);  // it was moving when the marker went
  EXPECT_LE(plant.last_step_s(), first_lost + camera.frame_period_s());
  EXPECT_FALSE(plant.any_moving());
  const double moved = start[tree.joint_index("stage.x")] - plant.truth()[tree.joint_index("stage.x")];
  EXPECT_GT(moved, 0.1);
  EXPECT_LT(moved, 1.4);  // well short of the set-point
  // At rest the loop measured a second time, the mapping restarted at its estimate, before it
  // gave up: a covered marker stays lost (a wrong pose of one averaged frame would not).
  int again = 0;
  for (const std::string& line : c.log().tail(200)) again += line.find("measuring again") != std::string::npos;
  EXPECT_EQ(again, 1);
  EXPECT_NE(r.reason.find("still lost at rest"), std::string::npos) << r.reason;
}

}  // namespace
}  // namespace semtwin::control
