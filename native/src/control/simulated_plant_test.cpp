#include "control/simulated_plant.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "control/controller.hpp"
#include "core/error.hpp"
#include "setup/json_reader.hpp"

namespace semtwin::control {
namespace {

const std::string kMotorised = std::string(SEMTWIN_SOURCE_DIR) + "/scenes/hitachi_s4500_motorised.json";

struct Plant {
  semtwin::Setup setup = load_setup(kMotorised);
  KinematicTree tree{setup};
  int index(const std::string& j) const { return tree.joint_index(j); }
};

// Steps until the move has ended; returns the true displacement.
double move(SimulatedPlant& p, const std::string& joint, long long steps, int index) {
  const double before = p.truth()[index];
  p.move_steps(joint, steps);
  while (p.status(joint).state == MotionState::moving) p.wait_s(0.01);
  return p.truth()[index] - before;
}

TEST(SimulatedPlant, ReadsTheActuatorsFromTheSetup) {
  Plant s;
  SimulatedPlant p(s.setup);
  ASSERT_EQ(p.axes().size(), 11u);
  EXPECT_EQ(p.axis("stage.x").actuator.drive, DriveType::Stepper);
  EXPECT_EQ(p.axis("left.a").actuator.drive, DriveType::StickSlip);
  EXPECT_DOUBLE_EQ(p.axis("stage.x").step, 0.0005);
  EXPECT_EQ(p.axis("stage.x").actuator.max_steps_per_command, 4000);
  EXPECT_THROW(p.axis("stage.nope"), InvalidInput);
  // The manual reference set-up has nothing to actuate.
  const semtwin::Setup manual = load_setup(std::string(SEMTWIN_SOURCE_DIR) + "/scenes/hitachi_s4500.json");
  try {
    SimulatedPlant none(manual);
    FAIL() << "a set-up without actuators was accepted";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("declares no actuators"), std::string::npos) << e.what();
  }
}

// The set-up's actuators are validated like every other field: the JSON path and what is wrong.
TEST(SetupActuators, BadDeclarationsAreRefusedWithTheField) {
  std::ifstream in(kMotorised);
  const nlohmann::json good = nlohmann::json::parse(in);
  const auto refused = [&](int index, const std::string& key, const nlohmann::json& value, const std::string& expected) {
    nlohmann::json bad = good;
    bad["actuators"][index][key] = value;
    try {
      parse_setup(bad.dump(), std::string(SEMTWIN_SOURCE_DIR) + "/scenes", "m.json");
      FAIL() << "accepted " << key << " = " << value;
    } catch (const InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
    }
  };
  refused(0, "drive", "servo", "m.json: actuators[0].drive: unknown drive 'servo'");
  refused(0, "joint", "left.mount", "actuators[0].joint: joint 'left.mount' is fixed");
  refused(1, "joint", "stage.x", "actuators[1].joint: joint 'stage.x' is actuated twice");
  refused(0, "joint", "stage.q", "no joint named 'stage.q'");
  refused(0, "max_steps_per_command", 0, "actuators[0].max_steps_per_command");
  refused(0, "speed", 1, "unknown field 'speed'");
}

TEST(SimulatedPlant, RefusesOversizedCommandsAndLeavingTheLimits) {
  Plant s;
  SimulatedPlant p(s.setup);
  EXPECT_THROW(p.move_steps("stage.x", 4001), InvalidInput);
  // stage.z: home 15 mm, upper limit 28 mm: 1000 steps of 0.5 um is fine, queued again and again
  // until the count would pass 28 mm.
  long long queued = 0;
  EXPECT_THROW(
      {
        for (int k = 0; k < 100; ++k) {
          p.move_steps("stage.z", 1000);
          queued += 1000;
        }
      },
      InvalidInput);
  EXPECT_EQ(queued, 26000);  // 15 + 26 * 0.5 = 28 mm
}

TEST(SimulatedPlant, CommandsTakeEffectAfterTheLatency) {
  Plant s;
  PlantOptions o;
  o.latency_s = 0.05;
  SimulatedPlant p(s.setup, o);
  p.move_steps("stage.x", 100);
  EXPECT_EQ(p.status("stage.x").state, MotionState::moving);
  p.wait_s(0.049);
  EXPECT_EQ(p.status("stage.x").counted_steps, 0);
  p.wait_s(0.002 + 10.0 / 4000);  // 4000 steps/s: about 10 steps in
  EXPECT_GT(p.status("stage.x").counted_steps, 5);
  EXPECT_LT(p.status("stage.x").counted_steps, 20);
  p.wait_s(1);
  EXPECT_EQ(p.status("stage.x").state, MotionState::done);
  EXPECT_EQ(p.status("stage.x").counted_steps, 100);
}

TEST(SimulatedPlant, StepperHasBacklashPitchErrorAndDrift) {
  Plant s;
  PlantOptions o;
  o.seed = 7;
  o.stepper_backlash_spread = 0;  // the nominal dead band
  SimulatedPlant p(s.setup, o);
  const int x = s.index("stage.x");
  const double step = 0.0005;
  const double out = move(p, "stage.x", 1000, x);
  const double back = move(p, "stage.x", -1000, x);
  // One way the carriage lags the motor by half the dead band, coming back it loses the whole
  // band: counted the same, the truth is not.
  const double half = 0.5 * o.stepper_backlash_steps;
  EXPECT_NEAR(out, (1000 - half) * step, o.stepper_pitch_error * 1000 * step + 0.5 * step);
  EXPECT_NEAR(out + back, half * step * (out / ((1000 - half) * step)), 0.5 * step);  // ends half a band past its start
  EXPECT_EQ(p.status("stage.x").counted_steps, 0);
  EXPECT_NE(out, 1000 * step);
  // Drift: still, the truth creeps.
  const double still = p.truth()[x];
  p.wait_s(10);
  const double crept = p.truth()[x] - still;
  EXPECT_GT(std::abs(crept), 0);
  EXPECT_LE(std::abs(crept), 10 * o.stepper_drift_mm_per_s + 1e-12);
}

// Each stepper's dead band is drawn within 30 % of the nominal 20 steps: after a long move, the
// steps back that do not move the carriage (the band crossed) differ per axis.
TEST(SimulatedPlant, EachStepperDrawsItsOwnBacklash) {
  Plant s;
  PlantOptions o;
  o.seed = 7;
  o.stepper_drift_mm_per_s = 0;
  SimulatedPlant p(s.setup, o);
  std::vector<int> bands;
  for (const char* joint : {"stage.x", "stage.y", "stage.z"}) {
    const int i = s.index(joint);
    move(p, joint, 1000, i);  // the band taken up forwards
    const double there = p.truth()[i];
    int idle = 0;
    while (idle < 100 && p.truth()[i] == there) {
      move(p, joint, -1, i);
      ++idle;
    }
    bands.push_back(idle - 1);  // the last step moved it
  }
  for (int b : bands) {
    EXPECT_GE(b, 0.7 * o.stepper_backlash_steps - 1);
    EXPECT_LE(b, 1.3 * o.stepper_backlash_steps + 1);
  }
  EXPECT_FALSE(bands[0] == bands[1] && bands[1] == bands[2]);
}

TEST(SimulatedPlant, StickSlipStepsDependOnDirectionVaryAndShrinkUnderLoad) {
  Plant s;
  PlantOptions o;
  o.seed = 3;
  SimulatedPlant p(s.setup, o);
  const int c = s.index("left.c");
  const double step = p.axis("left.c").step;
  const double fwd = move(p, "left.c", 20000, c) / (20000 * step);
  const double bwd = -move(p, "left.c", -20000, c) / (20000 * step);
  EXPECT_GT(std::abs(fwd - bwd), 0.01) << "forward and backward steps are the same size";
  EXPECT_GT(fwd, 0.7 * 0.99);
  EXPECT_LT(fwd, 1.3 * 1.01);
  // The same command twice does not give the same travel (step-to-step variation)...
  const double a = move(p, "left.c", 100, c), b = move(p, "left.c", -100, c);
  const double a2 = move(p, "left.c", 100, c);
  EXPECT_NE(a, a2);
  (void)b;
  // ...and a revolute channel holding its arm out level (left.a at 0: the forearm horizontal)
  // steps shorter than one near 90 degrees, where gravity is along its arm.
  PlantOptions heavy = o;
  heavy.stick_slip_jitter = 0;
  SimulatedPlant level(s.setup, heavy);
  Configuration upright = s.tree.home();
  upright[s.index("left.a")] = 89;
  SimulatedPlant raised(s.setup, upright, heavy);
  const int ia = s.index("left.a");
  const double at_level = move(level, "left.a", 10000, ia);
  const double at_raised = move(raised, "left.a", 10000, ia);
  EXPECT_LT(at_level, 0.8 * at_raised);
}

TEST(SimulatedPlant, StopAndEmergencyStop) {
  Plant s;
  SimulatedPlant p(s.setup);
  p.move_steps("stage.y", 1000);  // 0.25 s at 4000 steps/s
  p.wait_s(0.05);
  p.stop("stage.y");
  p.wait_s(0.004);
  EXPECT_EQ(p.status("stage.y").state, MotionState::moving);  // the stop takes the latency too
  p.wait_s(0.002);
  const long long at_stop = p.status("stage.y").counted_steps;
  EXPECT_EQ(p.status("stage.y").state, MotionState::idle);
  p.wait_s(0.1);
  EXPECT_EQ(p.status("stage.y").counted_steps, at_stop);
  EXPECT_GT(at_stop, 150);
  EXPECT_LT(at_stop, 250);

  p.move_steps("stage.x", 1000);
  p.move_steps("stage.z", 1000);
  p.wait_s(0.02);
  p.emergency_stop();  // at once, every axis
  const Configuration frozen = p.truth();
  p.wait_s(0.5);
  EXPECT_FALSE(p.any_moving());
  EXPECT_NEAR((p.truth() - frozen).cwiseAbs().maxCoeff(), 0.0, 0.5 * PlantOptions{}.stepper_drift_deg_per_s + 1e-9);  // the drift only
  EXPECT_EQ(p.status("stage.x").message, "emergency stop");
  EXPECT_THROW(p.move_steps("stage.x", 10), Error);
  p.reset();
  EXPECT_NO_THROW(p.move_steps("stage.x", 10));
}

TEST(SimulatedPlant, SeedsRepeat) {
  Plant s;
  PlantOptions o;
  o.seed = 11;
  SimulatedPlant a(s.setup, o), b(s.setup, o);
  for (SimulatedPlant* p : {&a, &b}) {
    p->move_steps("left.b", 5000);
    p->move_steps("stage.x", -700);
    p->wait_s(1);
  }
  EXPECT_EQ(a.truth(), b.truth());
  o.seed = 12;
  SimulatedPlant c(s.setup, o);
  c.move_steps("left.b", 5000);
  c.move_steps("stage.x", -700);
  c.wait_s(1);
  EXPECT_NE(a.truth(), c.truth());
}

TEST(SimulatedPlant, PlantSpec) {
  EXPECT_EQ(parse_plant_spec("sim").seed, 1u);
  EXPECT_EQ(parse_plant_spec("sim:42").seed, 42u);
  EXPECT_THROW(parse_plant_spec("sim:x"), InvalidInput);
  EXPECT_THROW(parse_plant_spec("tcp:1"), InvalidInput);
}

TEST(DeadReckoning, CountsStepsAndMissesTheTruth) {
  Plant s;
  SimulatedPlant p(s.setup);
  Configuration goal = s.tree.home();
  goal[s.index("stage.x")] += 1.2;   // more than one command's worth
  goal[s.index("stage.rz")] = 359;   // the short way round
  const long long steps = dead_reckon(p, goal);
  EXPECT_EQ(steps, 2400 + 100);
  EXPECT_NEAR(p.counted_value("stage.x"), goal[s.index("stage.x")], 1e-9);
  EXPECT_NEAR(p.counted_value("stage.rz"), 359, 1e-9);
  const double miss = p.truth()[s.index("stage.x")] - goal[s.index("stage.x")];
  EXPECT_GT(std::abs(miss), 0.0005);  // backlash and pitch: off by more than a step
}

}  // namespace
}  // namespace semtwin::control
