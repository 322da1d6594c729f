// Repeatability and correct matches on the Oxford affine sequences, with their true homographies.
// Floors sit a little under what this implementation reaches (docs/surf.md has the figures and
// OpenCV contrib SURF's, which the issue asks us to beat), so a regression fails here.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <map>
#include <string>
#include <tuple>
#include <vector>

#include "features/evaluation.hpp"
#include "core/parallel.hpp"

namespace semtwin {
namespace {

std::string data(const std::string& name) { return std::string(SEMTWIN_TEST_DATA_DIR "/oxford/") + name; }

struct Pair {
  const char* sequence;
  int to;
  // 0: SurfOptions' defaults (6 layers, threshold 28); 4: Bay's layout at threshold 16 (the default
  // before); 5: OpenCV's nOctaveLayers = 3 at threshold 16.
  int layers;
  // Repeatability floor; < 0: not measured. Measured once per pair, for the default configuration,
  // and not where cv::evaluateFeatureDetector gives no figure (-1: graf 1->5 and 1->6). The pairs
  // are measured concurrently, one per core.
  double min_repeatability;
  int min_correct;
};

SurfOptions options_for(int layers) {
  SurfOptions o;
  if (layers != 0) {
    o.layers = layers;
    o.hessian_threshold = 16.0;
  }
  return o;
}

// Floors a little under the measured values (docs/surf.md); results are deterministic. The
// default's repeatability floors on boat also stay above OpenCV contrib SURF's (0.704, 0.711,
// 0.665, 0.430 for 1->2, 3, 4, 6).
const std::vector<Pair> kDefault = {
    {"graf", 2, 0, 0.71, 1010},  {"graf", 3, 0, 0.63, 355},   {"graf", 4, 0, 0.30, 82},   {"graf", 5, 0, -1, 20},
    {"graf", 6, 0, -1, 2},       {"boat", 2, 0, 0.715, 1260}, {"boat", 3, 0, 0.712, 960}, {"boat", 4, 0, 0.72, 735},
    {"boat", 5, 0, 0.73, 460},   {"boat", 6, 0, 0.44, 42}};
// Bay's 4 layers and OpenCV's scale sampling: matches only (their repeatability is in
// docs/surf.md, from one-off runs).
const std::vector<Pair> kBayLayers = {{"graf", 2, 4, -1, 940},  {"graf", 3, 4, -1, 345}, {"graf", 4, 4, -1, 85},
                                      {"boat", 2, 4, -1, 1075}, {"boat", 3, 4, -1, 750}, {"boat", 4, 4, -1, 470},
                                      {"boat", 5, 4, -1, 260},  {"boat", 6, 4, -1, 28}};
const std::vector<Pair> kOpenCVLayers = {{"graf", 2, 5, -1, 1075}, {"graf", 3, 5, -1, 385}, {"graf", 4, 5, -1, 88},
                                         {"boat", 2, 5, -1, 1280}, {"boat", 3, 5, -1, 920}, {"boat", 4, 5, -1, 655},
                                         {"boat", 5, 5, -1, 335},  {"boat", 6, 5, -1, 36}};

struct Measured {
  std::size_t features1 = 0, features2 = 0;
  double repeatability = -1;
  int correct = 0;
};

using Key = std::tuple<std::string, int, int>;  // sequence, image, layers

// Every pair of both suites, measured on first use on all cores (the measurements are independent
// and deterministic; this only shortens the wall time).
const Measured& measured(const Pair& wanted) {
  static const std::map<Key, Measured> table = [] {
    std::vector<Pair> pairs = kDefault;
    pairs.insert(pairs.end(), kBayLayers.begin(), kBayLayers.end());
    pairs.insert(pairs.end(), kOpenCVLayers.begin(), kOpenCVLayers.end());
    // img1's features are shared by the five pairs of a sequence.
    std::vector<std::pair<std::string, int>> firsts;
    for (const Pair& p : pairs) {
      if (std::find(firsts.begin(), firsts.end(), std::make_pair(std::string(p.sequence), p.layers)) == firsts.end()) {
        firsts.emplace_back(p.sequence, p.layers);
      }
    }
    std::vector<SurfFeatures> first(firsts.size());
    parallel_for(static_cast<int>(firsts.size()), 0, [&](int begin, int end) {
      for (int k = begin; k < end; ++k) {
        const SurfOptions options = options_for(firsts[k].second);
        first[k] = detect_and_describe(read_gray_image(data(firsts[k].first + "/img1.png")), options);
      }
    });
    std::vector<Measured> out(pairs.size());
    parallel_for(static_cast<int>(pairs.size()), 0, [&](int begin, int end) {
      for (int k = begin; k < end; ++k) {
        const Pair& p = pairs[k];
        const std::string seq = p.sequence;
        const std::size_t f = std::find(firsts.begin(), firsts.end(), std::make_pair(seq, p.layers)) - firsts.begin();
        const SurfFeatures& fa = first[f];
        const SurfOptions options = options_for(p.layers);
        const GrayImage b = read_gray_image(data(seq + "/img" + std::to_string(p.to) + ".png"));
        const SurfFeatures fb = detect_and_describe(b, options);
        const Eigen::Matrix3d h = read_homography(data(seq + "/H1to" + std::to_string(p.to) + "p"));
        MatchOptions o;
        o.mutual = false;
        out[k].features1 = fa.features.size();
        out[k].features2 = fb.features.size();
        out[k].correct = correct_matches(fa.features, fb.features, match_descriptors(fa, fb, o), h);
        if (p.min_repeatability >= 0) {
          out[k].repeatability =
              repeatability(read_gray_image(data(seq + "/img1.png")), b, h, fa.features, fb.features);
        }
      }
    });
    std::map<Key, Measured> t;
    for (std::size_t k = 0; k < pairs.size(); ++k) t[{pairs[k].sequence, pairs[k].to, pairs[k].layers}] = out[k];
    return t;
  }();
  return table.at({wanted.sequence, wanted.to, wanted.layers});
}

class Oxford : public ::testing::TestWithParam<Pair> {};

TEST_P(Oxford, RepeatableAndMatchable) {
  const Pair p = GetParam();
  const Measured& m = measured(p);
  if (p.min_repeatability >= 0) {
    std::printf("%s 1->%d, %d layers: %zu / %zu features, repeatability %.3f, correct ratio-0.8 matches %d\n",
                p.sequence, p.to, options_for(p.layers).layers, m.features1, m.features2, m.repeatability, m.correct);
    EXPECT_GE(m.repeatability, p.min_repeatability);
  } else {
    std::printf("%s 1->%d, %d layers: %zu / %zu features, correct ratio-0.8 matches %d\n", p.sequence, p.to,
                options_for(p.layers).layers, m.features1, m.features2, m.correct);
  }
  EXPECT_GE(m.correct, p.min_correct);
}

INSTANTIATE_TEST_SUITE_P(Default, Oxford, ::testing::ValuesIn(kDefault));
INSTANTIATE_TEST_SUITE_P(BayLayers, Oxford, ::testing::ValuesIn(kBayLayers));
INSTANTIATE_TEST_SUITE_P(OpenCVLayers, Oxford, ::testing::ValuesIn(kOpenCVLayers));

}  // namespace
}  // namespace semtwin
