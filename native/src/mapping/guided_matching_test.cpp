#include "mapping/guided_matching.hpp"

#include <gtest/gtest.h>

#include "core/error.hpp"

namespace semtwin::mapping {
namespace {

// Three identical features in a row: only where they are predicted tells them apart.
SurfFeatures row_of_identical(double x0) {
  SurfFeatures f;
  f.descriptors = Descriptors::Zero(3, 64);
  for (int i = 0; i < 3; ++i) {
    Feature p;
    p.x = x0 + 20 * i;
    p.y = 50;
    p.laplacian = 1;
    f.features.push_back(p);
    f.descriptors(i, 0) = 1.0f;
  }
  return f;
}

TEST(GuidedMatching, TellsRepeatedFeaturesApartByWhereTheyShouldBe) {
  const SurfFeatures frame = row_of_identical(103), map = row_of_identical(100);
  Eigen::Matrix2Xd predicted(2, 3);
  predicted << 102, 122, 142, 50, 50, 50;
  const std::vector<Match> m = match_guided(frame, map, predicted);
  ASSERT_EQ(m.size(), 3u);
  for (const Match& x : m) EXPECT_EQ(x.query, x.train);
  // A global ratio test finds all three ambiguous.
  EXPECT_TRUE(match_descriptors(frame, map).empty());
}

TEST(GuidedMatching, NoCandidateFarFromItsPredictionOrOfTheOtherSign) {
  SurfFeatures frame = row_of_identical(103);
  const SurfFeatures map = row_of_identical(100);
  Eigen::Matrix2Xd predicted(2, 3);
  predicted << 102, 500, std::nan(""), 50, 50, 50;
  frame.features[0].laplacian = -1;
  EXPECT_TRUE(match_guided(frame, map, predicted).empty());
  EXPECT_THROW(match_guided(frame, map, Eigen::Matrix2Xd(2, 2)), InvalidInput);
}

}  // namespace
}  // namespace semtwin::mapping
