// Repeatability and correct matches on the Oxford affine sequences, with their true homographies.
// Floors sit a little under what this implementation reaches (docs/surf.md has the figures), so a
// regression fails here; the last column is OpenCV contrib SURF's figure the issue asks us to beat.
#include <gtest/gtest.h>

#include <cstdio>
#include <map>

#include "features/evaluation.hpp"

namespace semtwin {
namespace {

std::string data(const std::string& name) { return std::string(SEMTWIN_SOURCE_DIR "/../shared/data/oxford/") + name; }

struct Pair {
  const char* sequence;
  int to;
  int layers;                // 4: Bay's layout, our default; 5: OpenCV's nOctaveLayers = 3
  double min_repeatability;  // < 0: cv::evaluateFeatureDetector gives no figure (-1) for the pair
  int min_correct;
};

class Oxford : public ::testing::TestWithParam<Pair> {};

TEST_P(Oxford, RepeatableAndMatchable) {
  const Pair p = GetParam();
  const std::string seq = p.sequence;
  GrayImage a = read_gray_image(data(seq + "/img1.png"));
  GrayImage b = read_gray_image(data(seq + "/img" + std::to_string(p.to) + ".png"));
  const Eigen::Matrix3d h = read_homography(data(seq + "/H1to" + std::to_string(p.to) + "p"));
  SurfOptions options;
  options.layers = p.layers;
  // img1's features are shared by the five pairs of a sequence.
  static std::map<std::pair<std::string, int>, SurfFeatures> first;
  auto found = first.find({seq, p.layers});
  if (found == first.end()) found = first.emplace(std::make_pair(seq, p.layers), detect_and_describe(a, options)).first;
  const SurfFeatures& fa = found->second;
  const SurfFeatures fb = detect_and_describe(b, options);
  const double rep = repeatability(a, b, h, fa.features, fb.features);
  MatchOptions o;
  o.mutual = false;
  const int correct = correct_matches(fa.features, fb.features, match_descriptors(fa, fb, o), h);
  std::printf("%s 1->%d, %d layers: %zu / %zu features, repeatability %.3f, correct ratio-0.8 matches %d\n",
              p.sequence, p.to, p.layers, fa.features.size(), fb.features.size(), rep, correct);
  if (p.min_repeatability >= 0) EXPECT_GE(rep, p.min_repeatability);
  EXPECT_GE(correct, p.min_correct);
}

// Floors a little under the measured values (docs/surf.md); results are deterministic.
INSTANTIATE_TEST_SUITE_P(
    Default, Oxford,
    ::testing::Values(Pair{"graf", 2, 4, 0.67, 870}, Pair{"graf", 3, 4, 0.59, 310}, Pair{"graf", 4, 4, 0.30, 75},
                      Pair{"graf", 5, 4, -1, 17}, Pair{"graf", 6, 4, -1, 1}, Pair{"boat", 2, 4, 0.68, 980},
                      Pair{"boat", 3, 4, 0.65, 740}, Pair{"boat", 4, 4, 0.63, 420}, Pair{"boat", 5, 4, 0.59, 225},
                      Pair{"boat", 6, 4, 0.35, 22}));
INSTANTIATE_TEST_SUITE_P(
    OpenCVLayers, Oxford,
    ::testing::Values(Pair{"graf", 2, 5, 0.67, 1000}, Pair{"graf", 3, 5, 0.60, 360}, Pair{"graf", 4, 5, 0.29, 82},
                      Pair{"boat", 2, 5, 0.69, 1170}, Pair{"boat", 3, 5, 0.67, 860}, Pair{"boat", 4, 5, 0.66, 590},
                      Pair{"boat", 5, 5, 0.63, 295}, Pair{"boat", 6, 5, 0.36, 31}));

}  // namespace
}  // namespace semtwin
