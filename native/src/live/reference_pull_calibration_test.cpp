#include "live/reference_pull_calibration.hpp"

#include <gtest/gtest.h>

#include "core/error.hpp"
#include "setup/setup.hpp"

namespace semtwin::live {
namespace {

const std::string kReference = std::string(SEMTWIN_SOURCE_DIR) + "/scenes/hitachi_s4500.json";

TEST(PullCalibration, PlansTheRotationsEitherSideAndTurnsTheirMappingsIntoThePull) {
  // A mapper that pulls 0.2 of the reference's offset on every joint: the planned references
  // are the revolute joints at +-delta, and the result holds 0.2 in their columns, 0 elsewhere.
  const KinematicTree tree(load_setup(kReference));
  const std::vector<std::string> names = tree.joints_moving("marker");
  std::vector<int> solved;
  for (const std::string& n : names) solved.push_back(tree.joint_index(n));
  const Configuration q = tree.with(tree.home(), {{"stage.tilt", 2.0}, {"stage.rz", 0.0}});
  PullCalibration c(tree, q, solved, GrayImage(8, 8), 1.0);
  int planned = 0;
  while (!c.done()) {
    const Configuration at = c.next();
    Configuration mapped = q;
    for (int j : solved) mapped[j] += 0.2 * std::remainder(at[j] - q[j], 360.0);
    c.record(mapped);
    ++planned;
  }
  EXPECT_EQ(planned, 4);  // tilt and rz, each both ways (rz's minus side across its zero)
  const ReferencePull pull = c.result();
  ASSERT_TRUE(pull.known());
  for (std::size_t k = 0; k < solved.size(); ++k) {
    const bool revolute = tree.joint(solved[k]).type == JointType::Revolute;
    EXPECT_NEAR(pull.matrix()(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(k)), revolute ? 0.2 : 0.0, 1e-9)
        << names[k];
  }
  EXPECT_THROW(c.record(q), InvalidInput);
}

TEST(PullCalibration, ALostMappingLeavesThePullUnknownAndBadInputIsRefused) {
  const KinematicTree tree(load_setup(kReference));
  std::vector<int> solved;
  for (const std::string& n : tree.joints_moving("marker")) solved.push_back(tree.joint_index(n));
  PullCalibration c(tree, tree.home(), solved, GrayImage(8, 8), 1.0);
  c.record(std::nullopt);
  while (!c.done()) c.record(tree.home());
  EXPECT_FALSE(c.result().known());
  EXPECT_THROW(PullCalibration(tree, tree.home(), solved, GrayImage(), 1.0), InvalidInput);
  EXPECT_THROW(PullCalibration(tree, tree.home(), solved, GrayImage(8, 8), 0.0), InvalidInput);
}

}  // namespace
}  // namespace semtwin::live
