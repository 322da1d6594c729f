#include "mapping/frame_confidence.hpp"

#include <gtest/gtest.h>

namespace semtwin::mapping {
namespace {

const ConfidenceLimits kLimits{15, 1.0, 0.05, 0.05};

TEST(ConfidenceDoubts, NoneWithinTheLimitsAndOneForEachFigurePastThem) {
  EXPECT_TRUE(confidence_doubts({15, 1.0, 0.05, 0.05, {}}, kLimits).empty());
  const std::vector<std::string> doubts = confidence_doubts({9, 1.234, 0.0612, 0.2, {"stage.x"}}, kLimits);
  EXPECT_EQ(doubts, (std::vector<std::string>{"9 inliers", "RMS 1.23 px", "position sigma 0.061 mm",
                                              "the stage reaches the pose only within 0.200 mm",
                                              "stage.x at its limit"}));
  // Resting on the photometric step, few feature inliers are no doubt; its sigma still is.
  EXPECT_TRUE(confidence_doubts({9, 1.0, 0.05, 0.05, {}, true}, kLimits).empty());
  EXPECT_EQ(confidence_doubts({9, 1.0, 0.0612, 0.05, {}, true}, kLimits),
            (std::vector<std::string>{"position sigma 0.061 mm"}));
}

}  // namespace
}  // namespace semtwin::mapping
