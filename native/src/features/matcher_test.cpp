#include "features/matcher.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/error.hpp"

namespace semtwin {
namespace {

Descriptors random_unit(int rows, int cols, std::mt19937& rng) {
  std::normal_distribution<float> n(0.0f, 1.0f);
  Descriptors d(rows, cols);
  for (int i = 0; i < rows; ++i) {
    for (int k = 0; k < cols; ++k) d(i, k) = n(rng);
    d.row(i).normalize();
  }
  return d;
}

// The obvious double loop.
std::vector<Match> naive(const Descriptors& q, const Descriptors& t, const std::vector<int>& qs,
                         const std::vector<int>& ts, double ratio, bool mutual) {
  auto same = [&](int i, int j) { return qs.empty() || qs[i] == ts[j]; };
  auto ssd = [&](int i, int j) { return static_cast<double>((q.row(i) - t.row(j)).squaredNorm()); };
  std::vector<Match> out;
  for (int i = 0; i < q.rows(); ++i) {
    int best = -1;
    double d1 = INFINITY, d2 = INFINITY;
    for (int j = 0; j < t.rows(); ++j) {
      if (!same(i, j)) continue;
      const double d = ssd(i, j);
      if (d < d1) {
        d2 = d1;
        d1 = d;
        best = j;
      } else if (d < d2) {
        d2 = d;
      }
    }
    if (best < 0) continue;
    if (std::isfinite(d2) && !(std::sqrt(d1) < ratio * std::sqrt(d2))) continue;
    if (mutual) {
      int back = -1;
      double db = INFINITY;
      for (int k = 0; k < q.rows(); ++k)
        if (same(k, best) && ssd(k, best) < db) db = ssd(k, best), back = k;
      if (back != i) continue;
    }
    out.push_back({i, best, static_cast<float>(d1)});
  }
  return out;
}

TEST(Matcher, EqualsBruteForceDoubleLoop) {
  std::mt19937 rng(7);
  Descriptors train = random_unit(701, 64, rng);
  Descriptors query = random_unit(503, 64, rng);
  // Plant noisy copies so that the ratio test has true matches to keep.
  std::normal_distribution<float> noise(0.0f, 0.03f);
  for (int i = 0; i < 300; ++i) {
    for (int k = 0; k < 64; ++k) query(i, k) = train(2 * i + 1, k) + noise(rng);
    query.row(i).normalize();
  }
  std::vector<int> qs(503), ts(701);
  std::uniform_int_distribution<int> coin(0, 1);
  for (int& s : qs) s = coin(rng) ? 1 : -1;
  for (int i = 0; i < 300; ++i) qs[i] = 1;
  for (int& s : ts) s = coin(rng) ? 1 : -1;
  for (int i = 0; i < 300; ++i) ts[2 * i + 1] = 1;

  for (bool signs : {false, true}) {
    for (bool mutual : {false, true}) {
      for (double ratio : {0.8, 1.0}) {
        for (int threads : {1, 2}) {
          MatchOptions o;
          o.ratio = ratio;
          o.mutual = mutual;
          o.threads = threads;
          const std::vector<int> a = signs ? qs : std::vector<int>{}, b = signs ? ts : std::vector<int>{};
          std::vector<Match> got = match_descriptors(query, train, a, b, o);
          std::vector<Match> want = naive(query, train, a, b, ratio, mutual);
          ASSERT_EQ(got.size(), want.size()) << signs << mutual << ratio << threads;
          for (std::size_t k = 0; k < got.size(); ++k) {
            EXPECT_EQ(got[k].query, want[k].query);
            EXPECT_EQ(got[k].train, want[k].train);
            EXPECT_NEAR(got[k].distance, want[k].distance, 1e-5);
          }
          if (ratio < 1.0) EXPECT_GE(got.size(), 290u);
        }
      }
    }
  }
}

TEST(Matcher, HandlesEmptySetsAndRefusesBadInput) {
  std::mt19937 rng(8);
  Descriptors a = random_unit(10, 64, rng), b = random_unit(12, 64, rng), c = random_unit(5, 128, rng);
  EXPECT_TRUE(match_descriptors(a, Descriptors(0, 64), {}, {}).empty());
  EXPECT_THROW(match_descriptors(a, c, {}, {}), InvalidInput);
  EXPECT_THROW(match_descriptors(a, b, {1, 1}, {}), InvalidInput);
  MatchOptions o;
  o.ratio = 0.0;
  EXPECT_THROW(match_descriptors(a, b, {}, {}, o), InvalidInput);
  a(3, 3) = NAN;
  EXPECT_THROW(match_descriptors(a, b, {}, {}), InvalidInput);
}

}  // namespace
}  // namespace semtwin
