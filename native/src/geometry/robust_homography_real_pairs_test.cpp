// find_homography on real pairs with our own SURF matches (features/, ratio 0.8, mutual), against
// the Oxford data set's true homographies: the error must stay within a bound of the truth and at
// or below what the best of OpenCV's findHomography methods reached on the same matches
// (homography_real_pairs, docs/geometry.md; OpenCV is not run here, its figures are stated).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

#include "features/matcher.hpp"
#include "features/surf.hpp"
#include "geometry/grid_error.hpp"
#include "geometry/robust_homography.hpp"
#include "image/gray_image.hpp"

namespace semtwin::geometry {
namespace {

std::string oxford(const std::string& name) { return std::string(SEMTWIN_TEST_DATA_DIR "/oxford/") + name; }

TEST(RobustHomographyRealPairs, SurfMatchesGiveTheTrueHomography) {
  struct Case {
    const char* seq;
    int j;
    double bound_px;        // the symmetric transfer error must stay below this
    double opencv_best_px;  // the best OpenCV method on the same matches (USAC_MAGSAC, USAC_ACCURATE, USAC_MAGSAC)
  };
  // graf: viewpoint change (1->4 is 50 degrees; before the noise-level fit ours was 1.51 px there),
  // boat: zoom and rotation.
  const Case cases[] = {{"graf", 3, 0.40, 0.663}, {"graf", 4, 0.80, 0.741}, {"boat", 3, 0.25, 0.204}};
  SurfFeatures first;
  std::string first_seq;
  for (const Case& c : cases) {
    const GrayImage im1 = read_gray_image(oxford(std::string(c.seq) + "/img1.png"));
    const GrayImage imj = read_gray_image(oxford(std::string(c.seq) + "/img" + std::to_string(c.j) + ".png"));
    if (first_seq != c.seq) first = detect_and_describe(im1), first_seq = c.seq;
    const SurfFeatures fj = detect_and_describe(imj);
    const std::vector<Match> m = match_descriptors(first, fj);
    Eigen::Matrix2Xd src(2, m.size()), dst(2, m.size());
    for (std::size_t i = 0; i < m.size(); ++i) {
      src.col(i) << first.features[m[i].query].x, first.features[m[i].query].y;
      dst.col(i) << fj.features[m[i].train].x, fj.features[m[i].train].y;
    }
    Eigen::Matrix3d Ht;
    std::ifstream f(oxford(std::string(c.seq) + "/H1to" + std::to_string(c.j) + "p"));
    for (int i = 0; i < 9; ++i) f >> Ht(i / 3, i % 3);
    ASSERT_TRUE(bool(f)) << c.seq;
    const RobustHomography r = find_homography(src, dst);
    ASSERT_TRUE(r.found) << c.seq << " 1->" << c.j;
    const double e = symmetric_grid_error(r.H, Ht, {im1.width(), im1.height()}, {imj.width(), imj.height()}, 10);
    std::printf("  %-5s 1->%d: %zu SURF matches, %d inliers, symmetric transfer error %.3f px (best OpenCV %.3f)\n",
                c.seq, c.j, m.size(), r.num_inliers, e, c.opencv_best_px);
    EXPECT_LT(e, c.bound_px) << c.seq << " 1->" << c.j;
    EXPECT_LE(e, c.opencv_best_px) << c.seq << " 1->" << c.j;
  }
}

// graf 1->5 (60 degrees of viewpoint change) with our SURF: 12 of the 123 matches are within 3 px
// of the true H, and under the points' score wrong models beat it (ours 17.6 px on the default
// seed, RANSAC 6.4, LMEDS, RHO and the USACs above 600 px; RANSAC's worst over the 24 pairs is
// 12.23 px). With the features' scale and orientation (match_frames.hpp) the true plane is found:
// 10.8 px here, within 12.2 px for 40 of 40 seeds (docs/geometry.md).
TEST(RobustHomographyRealPairs, SurfFramesFindTheWideBaselinePlane) {
  const GrayImage im1 = read_gray_image(oxford("graf/img1.png")), im5 = read_gray_image(oxford("graf/img5.png"));
  const SurfFeatures f1 = detect_and_describe(im1), f5 = detect_and_describe(im5);
  const std::vector<Match> m = match_descriptors(f1, f5);
  const Eigen::Index n = Eigen::Index(m.size());
  Eigen::Matrix2Xd src(2, n), dst(2, n);
  MatchFrames frames{Eigen::VectorXd(n), Eigen::VectorXd(n), Eigen::VectorXd(n)};
  for (Eigen::Index i = 0; i < n; ++i) {
    const Feature &a = f1.features[m[i].query], &b = f5.features[m[i].train];
    src.col(i) << a.x, a.y;
    dst.col(i) << b.x, b.y;
    frames.scale_ratio(i) = b.scale / a.scale;
    frames.src_angle(i) = a.angle * M_PI / 180, frames.dst_angle(i) = b.angle * M_PI / 180;
  }
  Eigen::Matrix3d Ht;
  std::ifstream f(oxford("graf/H1to5p"));
  for (int i = 0; i < 9; ++i) f >> Ht(i / 3, i % 3);
  ASSERT_TRUE(bool(f));
  const RobustHomography points = find_homography(src, dst), framed = find_homography(src, dst, frames);
  ASSERT_TRUE(framed.found);
  const auto error = [&](const RobustHomography& r) {
    return r.found ? symmetric_grid_error(r.H, Ht, {im1.width(), im1.height()}, {im5.width(), im5.height()}, 10)
                   : INFINITY;
  };
  std::printf("  graf 1->5: %zu SURF matches; points %.3f px, with frames %.3f px (%d inliers)\n", m.size(),
              error(points), error(framed), framed.num_inliers);
  EXPECT_LT(error(framed), 12.2);
}

}  // namespace
}  // namespace semtwin::geometry
