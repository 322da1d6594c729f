#include "geometry/robust_homography.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <string>

#include "core/error.hpp"
#include "geometry/homography.hpp"

namespace semtwin::geometry {
namespace {

struct Matches {
  Eigen::Matrix2Xd src, dst;
  std::vector<bool> truth;  // true inlier
  Eigen::Matrix3d H;
};

// n matches in a 640 x 480 image, a fraction `outliers` of them random, the rest with sigma noise.
Matches make_matches(int n, double outliers, double sigma, std::uint64_t seed) {
  Matches m;
  m.H << 1.05, 0.1, 20, -0.07, 0.95, 15, 1.2e-4, -2e-4, 1;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ux(0, 640), uy(0, 480), u01(0, 1);
  std::normal_distribution<double> g(0, sigma);
  m.src.resize(2, n);
  m.dst.resize(2, n);
  m.truth.resize(n);
  for (int i = 0; i < n; ++i) {
    m.src.col(i) << ux(rng), uy(rng);
    m.truth[i] = u01(rng) >= outliers;
    if (m.truth[i]) m.dst.col(i) = apply_homography(m.H, m.src.col(i)) + Eigen::Vector2d(g(rng), g(rng));
    else m.dst.col(i) << ux(rng), uy(rng);
  }
  return m;
}

double mean_error_vs_truth(const Matches& m, const Eigen::Matrix3d& H) {
  double sum = 0;
  int n = 0;
  for (Eigen::Index i = 0; i < m.src.cols(); ++i) {
    if (!m.truth[i]) continue;
    sum += (apply_homography(H, m.src.col(i)) - apply_homography(m.H, m.src.col(i))).norm();
    ++n;
  }
  return sum / n;
}

TEST(RobustHomography, FindsTheInliersAmongHalfOutliers) {
  const Matches m = make_matches(500, 0.5, 1.0, 11);
  const RobustHomography r = find_homography(m.src, m.dst);
  ASSERT_TRUE(r.found);
  int tp = 0, fp = 0, fn = 0;
  for (int i = 0; i < 500; ++i) {
    tp += r.inliers[i] && m.truth[i];
    fp += r.inliers[i] && !m.truth[i];
    fn += !r.inliers[i] && m.truth[i];
  }
  EXPECT_GT(tp, 0.97 * (tp + fn));  // 3 px threshold keeps ~99 % of sigma = 1 px inliers
  EXPECT_LT(fp, 10);                // random matches falling within 3 px by chance
  EXPECT_EQ(r.num_inliers, tp + fp);
  // The refit on ~250 inliers with sigma 1 px: error against the true H of a fraction of a pixel.
  EXPECT_LT(mean_error_vs_truth(m, r.H), 0.3);
  EXPECT_NEAR(r.H(2, 2), 1.0, 1e-12);
  EXPECT_LT(r.iterations, 2000);  // the adaptive count stopped early
}

// Where good matches are rare, most random samples fail the oriented check. The budget counts
// scored models, not draws, so those refusals do not end the search before an all-good sample
// comes: with 12 % good matches and sigma 1 px, over 20 seeds, the true homography (within 2 px on
// average) is found 13 times; counting draws found it 3 times.
TEST(RobustHomography, FewGoodMatchesStillFindTheHomographyMostOfTheTime) {
  int found = 0, models_at_budget = 0;
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    const Matches m = make_matches(200, 0.88, 1.0, 100 + seed);
    RobustHomographyOptions o;
    o.seed = seed;
    const RobustHomography r = find_homography(m.src, m.dst, o);
    found += r.found && mean_error_vs_truth(m, r.H) < 2.0;
    models_at_budget += r.iterations == o.max_iterations;
  }
  EXPECT_GE(found, 10);
  EXPECT_GT(models_at_budget, 0);  // the budget was reached: the count of models is what stopped it
}

TEST(RobustHomography, ExactDataGivesExactHomography) {
  const Matches m = make_matches(100, 0.3, 0.0, 12);
  const RobustHomography r = find_homography(m.src, m.dst);
  ASSERT_TRUE(r.found);
  EXPECT_LT((r.H - m.H).norm() / m.H.norm(), 1e-9);
  EXPECT_LT(r.inlier_rms_px, 1e-6);
}

TEST(RobustHomography, DeterministicForASeed) {
  const Matches m = make_matches(300, 0.6, 1.0, 13);
  const RobustHomography a = find_homography(m.src, m.dst), b = find_homography(m.src, m.dst);
  EXPECT_EQ(a.H, b.H);
  EXPECT_EQ(a.inliers, b.inliers);
}

TEST(RobustHomography, RefinementLowersTheGeometricError) {
  Matches m = make_matches(200, 0.0, 1.0, 14);
  const Eigen::Matrix3d H0 = homography_dlt(m.src, m.dst);
  const Eigen::Matrix3d H1 = refine_homography(H0, m.src, m.dst);
  EXPECT_LT(transfer_errors(H1, m.src, m.dst).squaredNorm(), transfer_errors(H0, m.src, m.dst).squaredNorm());
  // At the optimum: no small change of any entry lowers the cost.
  const double c1 = transfer_errors(H1, m.src, m.dst).squaredNorm();
  for (int k = 0; k < 8; ++k)
    for (double step : {-1e-7, 1e-7}) {
      Eigen::Matrix3d Hp = H1;
      Hp(k / 3, k % 3) += step * std::max(1e-3, std::abs(H1(k / 3, k % 3)));
      EXPECT_GE(transfer_errors(Hp, m.src, m.dst).squaredNorm(), c1 - 1e-9);
    }
}

// Exact model points in mm (a 10 mm marker plane) to pixels at about 50 px/mm, 0.5 px noise on
// the pixels, 30 % outliers: with src_measured = false the final fit is on the forward error,
// the right one for exact source points in other units, and lands on the truth.
TEST(RobustHomography, ExactModelPointsInMillimetres) {
  Eigen::Matrix3d Ht;
  Ht << 48, 9, 300, -7, 52, 260, 4e-3, 2e-3, 1;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> mm(0, 10), px(0, 800);
  std::normal_distribution<double> noise(0, 0.5);
  const int n = 200;
  Eigen::Matrix2Xd src(2, n), dst(2, n);
  for (int i = 0; i < n; ++i) {
    src.col(i) << mm(rng), mm(rng);
    if (i % 10 < 3) dst.col(i) << px(rng), px(rng);
    else dst.col(i) = apply_homography(Ht, src.col(i)) + Eigen::Vector2d(noise(rng), noise(rng));
  }
  RobustHomographyOptions o;
  o.src_measured = false;
  const RobustHomography r = find_homography(src, dst, o);
  ASSERT_TRUE(r.found);
  double sum = 0;
  int cells = 0;
  for (double y = 0; y <= 10; y += 0.5)
    for (double x = 0; x <= 10; x += 0.5, ++cells)
      sum += (apply_homography(r.H, Eigen::Vector2d(x, y)) - apply_homography(Ht, Eigen::Vector2d(x, y))).norm();
  EXPECT_LT(sum / cells, 0.15);
  EXPECT_GE(r.num_inliers, 135);
  EXPECT_LE(r.num_inliers, 141);
}

TEST(RobustHomography, BadInputThrows) {
  const Matches m = make_matches(20, 0.0, 0.5, 15);
  EXPECT_THROW(find_homography(m.src.leftCols(3), m.dst.leftCols(3)), InvalidInput);
  EXPECT_THROW(find_homography(m.src, m.dst.leftCols(10)), InvalidInput);
  Eigen::Matrix2Xd nan = m.dst;
  nan(0, 5) = NAN;
  EXPECT_THROW(find_homography(m.src, nan), InvalidInput);
  RobustHomographyOptions o;
  o.threshold_px = 0;
  EXPECT_THROW(find_homography(m.src, m.dst, o), InvalidInput);
  o = {};
  o.confidence = 1;
  EXPECT_THROW(find_homography(m.src, m.dst, o), InvalidInput);
  o = {};
  o.max_iterations = 0;
  EXPECT_THROW(find_homography(m.src, m.dst, o), InvalidInput);
  o = {};
  o.lo_margin = -0.1;
  EXPECT_THROW(find_homography(m.src, m.dst, o), InvalidInput);
}

TEST(RobustHomography, CollinearPointsGiveNoHomography) {
  Eigen::Matrix2Xd s(2, 30), d(2, 30);
  for (int i = 0; i < 30; ++i) s.col(i) << i * 10.0, i * 5.0 + 3, d.col(i) << i * 7.0 + 1, i * 2.0;
  const RobustHomography r = find_homography(s, d);
  EXPECT_FALSE(r.found);
  EXPECT_EQ(r.num_inliers, 0);
}

// Real matches: OpenCV SIFT (4000 features, ratio test 0.8) between Oxford images 1 and j, against
// the data set's own homography. Error: |H x - H_true x| over a 20 px grid of image 1 whose true
// images fall inside image j. Skipped when the data are missing.
struct OxfordPair {
  Eigen::Matrix2Xd src, dst;
  Eigen::Matrix3d H;
  std::vector<Eigen::Vector2d> grid;
  bool ok = false;
};

OxfordPair oxford_pair(const std::string& seq, int j) {
  OxfordPair p;
  const std::string dir = std::string(SEMTWIN_TEST_DATA_DIR) + "/oxford/" + seq;
  const cv::Mat im1 = cv::imread(dir + "/img1.png", cv::IMREAD_GRAYSCALE);
  const cv::Mat imj = cv::imread(dir + "/img" + std::to_string(j) + ".png", cv::IMREAD_GRAYSCALE);
  std::ifstream f(dir + "/H1to" + std::to_string(j) + "p");
  for (int i = 0; i < 9; ++i) f >> p.H(i / 3, i % 3);
  if (im1.empty() || imj.empty() || !f) return p;
  cv::Ptr<cv::SIFT> sift = cv::SIFT::create(4000);
  std::vector<cv::KeyPoint> k1, kj;
  cv::Mat d1, dj;
  sift->detectAndCompute(im1, cv::noArray(), k1, d1);
  sift->detectAndCompute(imj, cv::noArray(), kj, dj);
  std::vector<std::vector<cv::DMatch>> knn;
  cv::BFMatcher(cv::NORM_L2).knnMatch(d1, dj, knn, 2);
  std::vector<std::pair<cv::Point2f, cv::Point2f>> m;
  for (const auto& k : knn)
    if (k.size() == 2 && k[0].distance < 0.8f * k[1].distance) m.push_back({k1[k[0].queryIdx].pt, kj[k[0].trainIdx].pt});
  p.src.resize(2, m.size());
  p.dst.resize(2, m.size());
  for (std::size_t i = 0; i < m.size(); ++i) p.src.col(i) << m[i].first.x, m[i].first.y, p.dst.col(i) << m[i].second.x, m[i].second.y;
  for (int y = 0; y < im1.rows; y += 20)
    for (int x = 0; x < im1.cols; x += 20) {
      const Eigen::Vector2d t = apply_homography(p.H, Eigen::Vector2d(x, y));
      if (t.x() >= 0 && t.y() >= 0 && t.x() < imj.cols && t.y() < imj.rows) p.grid.emplace_back(x, y);
    }
  p.ok = true;
  return p;
}

void grid_errors(const OxfordPair& p, const Eigen::Matrix3d& H, double* mean, double* max) {
  double sum = 0;
  *max = 0;
  for (const Eigen::Vector2d& g : p.grid) {
    const double e = (apply_homography(H, g) - apply_homography(p.H, g)).norm();
    sum += e;
    *max = std::max(*max, e);
  }
  *mean = sum / double(p.grid.size());
}

// graf 1->3 (a 40-degree change of viewpoint) holds a second group of ~125 matches along the bottom
// of the wall, 4-8 px off the true homography. Plain MSAC at 3 px scored a model bent to take them
// in (472 inliers) better than the true one (394), and a short adaptive count stopped the search in
// it: 1.81 px mean error over the image against 0.55 px for OpenCV's USAC. Over several seeds, so
// that a lucky sample cannot pass it; two more pairs guard
// against a fix for this pair alone (tests/python/test_geometry.py covers more).
TEST(RobustHomography, OxfordPairsAgreeWithTheTrueHomography) {
  struct Case {
    const char* seq;
    int j;
    double mean_bound, max_bound;
  };
  // Bounds slightly above the worst over the seeds measured (docs/geometry.md).
  const Case cases[] = {{"graf", 3, 0.6, 2.0}, {"graf", 2, 0.7, 2.0}, {"bikes", 3, 0.5, 2.1}};
  for (const Case& c : cases) {
    const OxfordPair p = oxford_pair(c.seq, c.j);
    ASSERT_TRUE(p.ok) << "Oxford data missing: " << SEMTWIN_TEST_DATA_DIR "/oxford/" << c.seq;
    for (std::uint64_t seed : {0x5e3717ull, 1ull, 2ull, 3ull, 4ull}) {
      RobustHomographyOptions o;
      o.seed = seed;
      const RobustHomography r = find_homography(p.src, p.dst, o);
      ASSERT_TRUE(r.found) << c.seq << " 1->" << c.j;
      double mean = 0, max = 0;
      grid_errors(p, r.H, &mean, &max);
      std::printf("  %-6s 1->%d seed %-7llu %4d matches %4d inliers, %3d samples: grid error mean %.3f px, max %.3f px\n",
                  c.seq, c.j, (unsigned long long)seed, int(p.src.cols()), r.num_inliers, r.iterations, mean, max);
      EXPECT_LT(mean, c.mean_bound) << c.seq << " 1->" << c.j << " seed " << seed;
      EXPECT_LT(max, c.max_bound) << c.seq << " 1->" << c.j << " seed " << seed;
    }
  }
}

}  // namespace
}  // namespace semtwin::geometry
