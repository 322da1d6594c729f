#include "features/descriptor.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "features/fast_hessian.hpp"
#include "features/surf.hpp"

namespace semtwin {
namespace {

GrayImage oxford(const char* name) {
  return read_gray_image(std::string(SEMTWIN_TEST_DATA_DIR "/oxford/") + name);
}

// The descriptor written the slow way: every cell's pixels visited one by one, the responses and
// sums as the paper states them. Pixels up to `margin` outside the image repeat the nearest edge
// pixel (as the integral's margin does), further out they count as zero.
// `slack` (optional) gets, per element, how much the 128-D split by sign could move there: where
// the response deciding a sign lies within 0.02 grey levels of zero, the integral's fixed point may
// see the other sign and put its partner in the other sum.
std::vector<float> direct_descriptor(const GrayImage& image, const Feature& f, bool extended, int margin,
                                     std::vector<double>* slack = nullptr) {
  std::vector<double> moved(extended ? 128 : 64, 0.0);
  const double s = f.scale, t = f.angle * M_PI / 180.0, half = std::max(1.0, s) / 2;
  double cell[21][21];
  for (int b = 0; b < 21; ++b)
    for (int a = 0; a < 21; ++a) {
      const double u = (a - 10) * s, v = (b - 10) * s;
      const double x = f.x + std::cos(t) * u - std::sin(t) * v, y = f.y + std::sin(t) * u + std::cos(t) * v;
      double sum = 0;
      int count = 0;
      for (int py = static_cast<int>(std::floor(y - half)) - 1; py <= y + half + 1; ++py)
        for (int px = static_cast<int>(std::floor(x - half)) - 1; px <= x + half + 1; ++px)
          if (px >= x - half && px < x + half && py >= y - half && py < y + half) {
            ++count;
            if (px >= -margin && py >= -margin && px < image.width() + margin && py < image.height() + margin) {
              sum += image.at(std::clamp(px, 0, image.width() - 1), std::clamp(py, 0, image.height() - 1));
            }
          }
      cell[b][a] = sum / count;
    }
  std::vector<double> d(extended ? 128 : 64, 0.0);
  for (int b = 0; b < 20; ++b)
    for (int a = 0; a < 20; ++a) {
      const double w = std::exp(-((a - 9.5) * (a - 9.5) + (b - 9.5) * (b - 9.5)) / (2 * 3.3 * 3.3));
      const double dx = w * (cell[b][a + 1] + cell[b + 1][a + 1] - cell[b][a] - cell[b + 1][a]);
      const double dy = w * (cell[b + 1][a] + cell[b + 1][a + 1] - cell[b][a] - cell[b][a + 1]);
      const int r = (b / 5) * 4 + a / 5;
      if (!extended) {
        d[4 * r] += dx;
        d[4 * r + 1] += dy;
        d[4 * r + 2] += std::abs(dx);
        d[4 * r + 3] += std::abs(dy);
      } else {
        if (std::abs(dy) < 0.02) {
          for (int e = 0; e < 4; ++e) moved[8 * r + e] += std::abs(dx);
        }
        if (std::abs(dx) < 0.02) {
          for (int e = 4; e < 8; ++e) moved[8 * r + e] += std::abs(dy);
        }
        d[8 * r + (dy < 0 ? 0 : 2)] += dx;
        d[8 * r + (dy < 0 ? 1 : 3)] += std::abs(dx);
        d[8 * r + (dx < 0 ? 4 : 6)] += dy;
        d[8 * r + (dx < 0 ? 5 : 7)] += std::abs(dy);
      }
    }
  double norm = 0;
  for (double v : d) norm += v * v;
  std::vector<float> out;
  for (double v : d) out.push_back(static_cast<float>(v / std::sqrt(norm)));
  if (slack) {
    slack->clear();
    for (double v : moved) slack->push_back(v / std::sqrt(norm));
  }
  return out;
}

TEST(Descriptor, EqualsTheDirectComputation) {
  GrayImage image = oxford("graf/img1.png");
  // With the margin the pipeline gives the integral.
  IntegralImage integral(image, 6, detector_margin(SurfOptions{}));
  std::vector<Feature> features = detect(image);
  ASSERT_GT(features.size(), 1000u);
  for (bool extended : {false, true}) {
    for (std::size_t k = 0; k < features.size(); k += 97) {
      std::vector<float> fast(extended ? 128 : 64);
      describe(integral, features[k], extended, fast.data());
      std::vector<double> slack;
      std::vector<float> slow = direct_descriptor(image, features[k], extended, integral.margin(), &slack);
      // A partner moved to the other sum also changes the vector's length, and so every element in
      // proportion: by at most the slack's own length.
      double moved = 0;
      for (double v : slack) moved += v * v;
      moved = std::sqrt(moved);
      double norm = 0;
      for (std::size_t i = 0; i < fast.size(); ++i) {
        ASSERT_NEAR(fast[i], slow[i], 2e-3 + slack[i] + 2 * moved * std::abs(slow[i]))
            << "feature " << k << " element " << i;
        norm += fast[i] * fast[i];
      }
      EXPECT_NEAR(norm, 1.0, 1e-5);
    }
  }
}

TEST(Descriptor, UnchangedByBrightnessAndContrast) {
  GrayImage image = oxford("boat/img1.png");
  GrayImage changed(image.width(), image.height());
  for (int y = 0; y < image.height(); ++y)
    for (int x = 0; x < image.width(); ++x) changed.at(x, y) = 0.6f * image.at(x, y) + 70.0f;
  IntegralImage a(image, 6), b(changed, 6);
  std::vector<Feature> features = detect(image);
  int checked = 0;
  for (const Feature& f : features) {
    const double reach = 15 * f.scale;  // the whole square inside: no zero padding involved
    if (f.x < reach || f.y < reach || f.x > image.width() - reach || f.y > image.height() - reach) continue;
    float da[64], db[64];
    describe(a, f, false, da);
    describe(b, f, false, db);
    double dot = 0;
    for (int i = 0; i < 64; ++i) dot += da[i] * db[i];
    EXPECT_GT(dot, 0.9995);
    ++checked;
  }
  EXPECT_GT(checked, 1000);
}

TEST(Surf, DescribesOnlyTheWantedFeaturesAndThoseExactlyAsAll) {
  const GrayImage image = oxford("boat/img1.png");
  SurfOptions options;
  options.roi = {100, 80, 300, 250};
  const SurfFeatures all = detect_and_describe(image, options);
  auto wanted = [](const Feature& f) { return f.x < 250; };
  const SurfFeatures some = detect_and_describe_where(image, options, wanted);
  ASSERT_EQ(some.features.size(), all.features.size());
  int described = 0;
  for (std::size_t i = 0; i < all.features.size(); ++i) {
    const Feature &a = all.features[i], &b = some.features[i];
    EXPECT_EQ(a.x, b.x);
    EXPECT_EQ(a.y, b.y);
    EXPECT_EQ(a.scale, b.scale);
    const auto row = static_cast<Eigen::Index>(i);
    if (wanted(a)) {
      EXPECT_EQ(a.angle, b.angle);
      EXPECT_TRUE(some.descriptors.row(row) == all.descriptors.row(row)) << "feature " << i;
      ++described;
    } else {
      EXPECT_EQ(b.angle, 0.0);
      EXPECT_EQ(some.descriptors.row(row).squaredNorm(), 0.0f);
    }
  }
  EXPECT_GT(described, 50);
  EXPECT_LT(described, static_cast<int>(all.features.size()));
}

}  // namespace
}  // namespace semtwin
