#include "live/motion_filter.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/error.hpp"

namespace semtwin::live {
namespace {

MotionFilterOptions one_joint(double density) {
  MotionFilterOptions o;
  o.acceleration_density = Eigen::VectorXd::Constant(1, density);
  return o;
}

TEST(MotionFilter, AtRestAveragesTheFramesAsTheirNoiseAllows) {
  MotionFilter f(one_joint(4.0));
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0, 0.1);
  const Eigen::MatrixXd R = Eigen::MatrixXd::Constant(1, 1, 0.01);
  double sum2 = 0;
  int n = 0;
  for (int k = 0; k < 2000; ++k) {
    f.update(k / 50.0, Eigen::VectorXd::Constant(1, 5.0 + noise(rng)), R);
    if (k > 200) sum2 += std::pow(f.position()[0] - 5.0, 2), ++n;
  }
  const double rms = std::sqrt(sum2 / n);
  // Far below a single frame's 0.1, and the filter's own sigma says so within a factor of 1.5.
  EXPECT_LT(rms, 0.05);
  EXPECT_GT(f.sigma()[0], rms / 1.5);
  EXPECT_LT(f.sigma()[0], rms * 1.5);
}

TEST(MotionFilter, AStartAtAKnownPositionWeighsTheNextFrameByWhatWasKnown) {
  // A registration: 20 frames at a known position, so the start is 20 times surer than a frame.
  const Eigen::MatrixXd R = Eigen::MatrixXd::Constant(1, 1, 0.01);
  MotionFilter known(one_joint(4.0)), fresh(one_joint(4.0));
  known.start_at(0.0, Eigen::VectorXd::Constant(1, 5.0), R / 20);
  fresh.update(0.0, Eigen::VectorXd::Constant(1, 5.0), R);
  known.update(0.02, Eigen::VectorXd::Constant(1, 5.21), R);
  fresh.update(0.02, Eigen::VectorXd::Constant(1, 5.21), R);
  // One frame 0.21 off: half of it after a frame's start; after the known one a 21st of it, and a
  // little more for the velocity, which the start leaves as unknown as ever (a turn may follow).
  EXPECT_NEAR(fresh.position()[0] - 5.0, 0.105, 0.02);
  EXPECT_GT(known.position()[0] - 5.0, 0.21 / 21);
  EXPECT_LT(known.position()[0] - 5.0, 0.2 * (fresh.position()[0] - 5.0));
  EXPECT_LT(known.sigma()[0], fresh.sigma()[0] / 2);
  EXPECT_THROW(known.start_at(0.0, Eigen::VectorXd::Constant(2, 5.0), R), InvalidInput);
}

TEST(MotionFilter, FollowsAKnobTurnWithLittleLag) {
  // 0.5 mm/s for 2 s between stops, frames at 50 Hz with 0.1 mm noise.
  MotionFilter f(one_joint(4.0));
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0, 0.1);
  const Eigen::MatrixXd R = Eigen::MatrixXd::Constant(1, 1, 0.01);
  double worst_moving = 0, sum2 = 0;
  int n = 0;
  for (int k = 0; k < 300; ++k) {
    const double t = k / 50.0;
    const double truth = t < 1 ? 10.0 : t < 3 ? 10.0 + 0.5 * (t - 1) : 11.0;
    f.update(t, Eigen::VectorXd::Constant(1, truth + noise(rng)), R);
    if (t > 1.5 && t < 3) worst_moving = std::max(worst_moving, std::abs(f.position()[0] - truth));
    if (t > 1.5) sum2 += std::pow(f.position()[0] - truth, 2), ++n;
  }
  EXPECT_LT(worst_moving, 0.12);
  EXPECT_LT(std::sqrt(sum2 / n), 0.05);
  EXPECT_NEAR(f.velocity()[0], 0.0, 0.2);  // stopped again
}

// The two-model filter against one model alone on the same frames: stops of 2 s between turns.
struct KnobRun {
  double rest_rms = 0, moving_rms = 0, worst_moving = 0;
};
KnobRun run_knob(const MotionFilterOptions& o, unsigned seed) {
  MotionFilter f(o);
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0, 0.1);
  const Eigen::MatrixXd R = Eigen::MatrixXd::Constant(1, 1, 0.01);
  double rest2 = 0, move2 = 0;
  int rest_n = 0, move_n = 0;
  KnobRun out;
  for (int k = 0; k < 50 * 12; ++k) {
    const double t = k / 50.0, phase = std::fmod(t, 4.0);  // turns of 2 s at 0.5 mm/s, then 2 s at rest
    const double turns = std::floor(t / 4.0);
    const double truth = turns + (phase < 2 ? 0.5 * phase : 1.0);
    f.update(t, Eigen::VectorXd::Constant(1, truth + noise(rng)), R);
    const double e = f.position()[0] - truth;
    if (t < 4) continue;
    if (phase < 2) move2 += e * e, ++move_n, out.worst_moving = std::max(out.worst_moving, std::abs(e));
    else if (phase > 2.5) rest2 += e * e, ++rest_n;
  }
  out.rest_rms = std::sqrt(rest2 / rest_n);
  out.moving_rms = std::sqrt(move2 / move_n);
  return out;
}

TEST(MotionFilter, TwoModelsAverageLongerAtRestWithoutLaggingATurn) {
  MotionFilterOptions imm = one_joint(4.0), single = one_joint(4.0);
  single.rest_density_fraction = 0;
  double imm_rest = 0, single_rest = 0, imm_move = 0, single_move = 0, worst = 0;
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const KnobRun a = run_knob(imm, seed), b = run_knob(single, seed);
    imm_rest += a.rest_rms / 5, single_rest += b.rest_rms / 5;
    imm_move += a.moving_rms / 5, single_move += b.moving_rms / 5;
    worst = std::max(worst, a.worst_moving);  // the first frames of an abrupt start
  }
  EXPECT_LT(imm_rest, 0.6 * single_rest) << "at rest: two models " << imm_rest << ", one " << single_rest;
  EXPECT_LT(imm_move, 1.3 * single_move) << "turning: two models " << imm_move << ", one " << single_move;
  EXPECT_LT(worst, 0.2) << "rest " << imm_rest << " vs " << single_rest << ", moving " << imm_move << " vs " << single_move;
}

TEST(MotionFilter, SetsAsideFramesFarOutsideItsPredictionAndStartsOverOnThreeInARow) {
  MotionFilter f(one_joint(4.0));
  const Eigen::MatrixXd R = Eigen::MatrixXd::Constant(1, 1, 1e-4);
  for (int k = 0; k < 50; ++k) f.update(k / 50.0, Eigen::VectorXd::Constant(1, 1.0), R);
  f.update(1.0, Eigen::VectorXd::Constant(1, 4.0), R);  // frames 3 mm off: set aside...
  f.update(1.02, Eigen::VectorXd::Constant(1, 4.0), R);
  EXPECT_EQ(f.restarts(), 0);
  EXPECT_EQ(f.set_aside(), 2);
  EXPECT_NEAR(f.position()[0], 1.0, 1e-3);
  f.update(1.04, Eigen::VectorXd::Constant(1, 4.0), R);  // ...until the third confirms them: start over there
  EXPECT_EQ(f.restarts(), 1);
  EXPECT_DOUBLE_EQ(f.position()[0], 4.0);
}

TEST(MotionFilter, RefusesMeasurementsOfTheWrongSizeOrNotFinite) {
  EXPECT_THROW(MotionFilter(MotionFilterOptions{}), InvalidInput);
  MotionFilter f(one_joint(1.0));
  EXPECT_THROW(f.update(0, Eigen::VectorXd::Zero(2), Eigen::MatrixXd::Identity(2, 2)), InvalidInput);
  EXPECT_THROW(f.update(0, Eigen::VectorXd::Constant(1, NAN), Eigen::MatrixXd::Identity(1, 1)), InvalidInput);
  EXPECT_FALSE(f.started());
}

}  // namespace
}  // namespace semtwin::live
