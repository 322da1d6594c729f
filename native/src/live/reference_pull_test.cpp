#include "live/reference_pull.hpp"

#include <gtest/gtest.h>

#include <random>

#include "core/error.hpp"

namespace semtwin::live {
namespace {

// x, y, z, rz (a full turn), tilt; a pull in the rotations' columns as the reference set-up's.
const std::vector<bool> kWraps{false, false, false, true, false};

Eigen::MatrixXd stage_pull() {
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(5, 5);
  a.col(3) << 0.03, 0.04, 0.03, 0.19, 0.14;
  a.col(4) << 0.08, 0.08, 0.06, 0.09, 0.21;
  return a;
}

Eigen::VectorXd pulled(const Eigen::MatrixXd& a, const Eigen::VectorXd& truth, const Eigen::VectorXd& reference) {
  return truth + a * (reference - truth);
}

TEST(ReferencePull, TakesTheReferencesPullOutOfTheMeasurement) {
  const Eigen::MatrixXd a = stage_pull();
  const ReferencePull pull(a, kWraps);
  std::mt19937 rng(3);
  std::normal_distribution<double> mm(0, 0.2), deg(0, 1.5);
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::VectorXd truth(5), reference(5);
    truth << 12.5 + mm(rng), 12.5 + mm(rng), 15 + mm(rng), 100 + deg(rng), 2 + deg(rng);
    reference = truth + Eigen::VectorXd((Eigen::VectorXd(5) << mm(rng), mm(rng), mm(rng), deg(rng), deg(rng)).finished());
    const Eigen::VectorXd m = pulled(a, truth, reference);
    EXPECT_GT((m - truth).tail<2>().cwiseAbs().maxCoeff(), 1e-3);
    EXPECT_LT((pull.corrected(m, reference) - truth).cwiseAbs().maxCoeff(), 1e-12) << "trial " << trial;
  }
}

TEST(ReferencePull, AFullTurnJointsOffsetIsTakenAcrossItsZero) {
  // The stage at rz 359.5 deg, the reference at 0.5: one degree ahead, not 359 behind.
  const ReferencePull pull(stage_pull(), kWraps);
  Eigen::VectorXd truth(5), reference(5);
  truth << 12.5, 12.5, 15, 359.5, 0;
  reference << 12.5, 12.5, 15, 0.5, 0;
  Eigen::VectorXd m = truth + stage_pull().col(3) * 1.0;
  EXPECT_NEAR(pull.corrected(m, reference)[3], 359.5, 1e-12);
  EXPECT_NEAR(pull.corrected(m, reference)[4], 0.0, 1e-12);
}

TEST(ReferencePull, UnknownChangesNothingAndFarOffsetsAreCapped) {
  Eigen::VectorXd m(5), reference(5);
  m << 12.5, 12.5, 15, 10, 2;
  reference << 12.5, 12.5, 15, 40, 2;
  EXPECT_EQ(ReferencePull().corrected(m, reference), m);
  const ReferencePull pull(stage_pull(), kWraps);
  const Eigen::VectorXd capped = pull.corrected(m, reference, 5.0);
  reference[3] = 15;  // 5 deg ahead: the same as 30 deg once capped
  EXPECT_LT((capped - pull.corrected(m, reference, 5.0)).norm(), 1e-12);
}

TEST(ReferencePull, ColumnsFromTwoMappingsEitherSideOfTheJoint) {
  const Eigen::MatrixXd a = stage_pull();
  Eigen::VectorXd truth(5);
  truth << 12.5, 12.5, 15, 0.2, 1;
  Eigen::VectorXd plus = truth, minus = truth;
  plus[3] += 1;
  minus[3] -= 1;
  const Eigen::VectorXd column = pull_column(pulled(a, truth, plus), pulled(a, truth, minus), 1.0, kWraps);
  EXPECT_LT((column - a.col(3)).norm(), 1e-12);
}

TEST(ReferencePull, RefusesWhatItCannotUse) {
  EXPECT_THROW(ReferencePull(Eigen::MatrixXd::Zero(5, 4), kWraps), InvalidInput);
  EXPECT_THROW(ReferencePull(Eigen::MatrixXd::Identity(5, 5), kWraps), InvalidInput);  // a pull of 1
  Eigen::MatrixXd nan = stage_pull();
  nan(0, 3) = NAN;
  EXPECT_THROW(ReferencePull(nan, kWraps), InvalidInput);
  const ReferencePull pull(stage_pull(), kWraps);
  EXPECT_THROW(pull.corrected(Eigen::VectorXd::Zero(4), Eigen::VectorXd::Zero(5)), InvalidInput);
  EXPECT_THROW(pull_column(Eigen::VectorXd::Zero(5), Eigen::VectorXd::Zero(5), 0.0, kWraps), InvalidInput);
}

}  // namespace
}  // namespace semtwin::live
