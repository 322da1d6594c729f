#include "features/fast_hessian.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/error.hpp"
#include "features/surf.hpp"
#include "image/test_images.hpp"

namespace semtwin {
namespace {

using test::random_image;

// The filters of Bay et al.'s figure 1 written out pixel by pixel, no integral image.
BoxHessian direct_hessian(const GrayImage& image, int size, int x, int y) {
  const int l = size / 3, r = (size - 1) / 2, m = (l - 1) / 2;
  double xx = 0, yy = 0, xy = 0;
  for (int v = -r; v <= r; ++v) {
    for (int u = -r; u <= r; ++u) {
      const double p = image.at(x + u, y + v);
      if (std::abs(v) <= l - 1) xx += (std::abs(u) <= m ? -2.0 : 1.0) * p;
      if (std::abs(u) <= l - 1) yy += (std::abs(v) <= m ? -2.0 : 1.0) * p;
      if (u != 0 && v != 0 && std::abs(u) <= l && std::abs(v) <= l) xy += (u * v > 0 ? 1.0 : -1.0) * p;
    }
  }
  const double area = static_cast<double>(size) * size;
  return {static_cast<float>(xx / area), static_cast<float>(yy / area), static_cast<float>(xy / area)};
}

TEST(FastHessian, FilterSizesFollowBay) {
  EXPECT_EQ(filter_size(0, 0), 9);
  EXPECT_EQ(filter_size(0, 3), 27);
  EXPECT_EQ(filter_size(1, 0), 15);
  EXPECT_EQ(filter_size(1, 3), 51);
  EXPECT_EQ(filter_size(2, 3), 99);
  EXPECT_EQ(filter_size(3, 3), 195);
}

TEST(FastHessian, BoxResponsesEqualDirectFilters) {
  GrayImage image = random_image(90, 70, 5);
  IntegralImage integral(image, 6);
  const float tol = 0.02f;  // fixed-point rounding, 1/64 grey level per pixel at most
  for (int size : {9, 15, 27, 51}) {
    for (int step : {1, 2, 4}) {
      ResponseLayer layer = compute_response_layer(integral, size, step, 0, 0, 1000, 1000);
      const int r = (size - 1) / 2;
      int checked = 0;
      for (int j = 0; j < layer.rows; ++j) {
        for (int i = 0; i < layer.cols; ++i) {
          const int x = i * step, y = j * step;
          const bool inside = x - r >= 0 && y - r >= 0 && x + r < 90 && y + r < 70;
          if (!inside) {
            ASSERT_EQ(layer.at(i, j), 0.0f);
            continue;
          }
          const BoxHessian d = direct_hessian(image, size, x, y);
          const BoxHessian b = box_hessian(integral, size, x, y);
          ASSERT_NEAR(b.dxx, d.dxx, tol);
          ASSERT_NEAR(b.dyy, d.dyy, tol);
          ASSERT_NEAR(b.dxy, d.dxy, tol);
          const float det = d.dxx * d.dyy - 0.81f * d.dxy * d.dxy;
          ASSERT_NEAR(layer.at(i, j), det, 0.05f + 1e-3f * std::abs(det)) << size << " " << step;
          ++checked;
        }
      }
      EXPECT_GT(checked, 0);
    }
  }
}

TEST(FastHessian, ThreadedLayersEqualSingleThreaded) {
  GrayImage image = random_image(200, 150, 6);
  IntegralImage integral(image, 6);
  ResponseLayer a = compute_response_layer(integral, 21, 1, 0, 0, 1000, 1000, 1);
  ResponseLayer b = compute_response_layer(integral, 21, 1, 0, 0, 1000, 1000, 2);
  EXPECT_EQ(a.det, b.det);
}

// A dark Gaussian blob of standard deviation t on a bright ground. Box filters are wider than the
// Gaussians they stand for (the 9x9 one's middle lobe is 3 pixels, a sigma-1.2 second derivative's
// 2.4), so the determinant peaks at sigma = 1.2 L / 9 of about 0.72 t rather than t; OpenCV's SURF
// shares the bias. What must hold is covariance: the same ratio at every size, the blob's centre,
// and a positive Laplacian sign (dark blob).
GrayImage blob(int size, double cx, double cy, double t, double contrast) {
  GrayImage image(size, size);
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x)
      image.at(x, y) = static_cast<float>(
          200.0 - contrast * std::exp(-((x - cx) * (x - cx) + (y - cy) * (y - cy)) / (2 * t * t)));
  return image;
}

TEST(FastHessian, GaussianBlobIsFoundAtItsScale) {
  double lowest = 1e9, highest = 0;
  for (double t : {3.2, 4.5, 6.0, 8.0, 11.0, 16.0}) {
    const double cx = 150.3, cy = 149.6;
    GrayImage image = blob(300, cx, cy, t, 150.0);
    SurfOptions options;
    options.hessian_threshold = 10;
    std::vector<Feature> found = detect(image, options);
    ASSERT_FALSE(found.empty()) << t;
    const Feature& f = found.front();  // strongest
    EXPECT_NEAR(f.x, cx, 0.1 * t) << t;
    EXPECT_NEAR(f.y, cy, 0.1 * t) << t;
    EXPECT_EQ(f.laplacian, 1);
    const double ratio = f.scale / t;
    EXPECT_NEAR(ratio, 0.72, 0.06) << "blob sigma " << t << " detected at " << f.scale;
    lowest = std::min(lowest, ratio);
    highest = std::max(highest, ratio);
  }
  EXPECT_LT(highest - lowest, 0.08);  // scale covariant across a factor of 5
}

TEST(FastHessian, BrightBlobHasNegativeLaplacian) {
  GrayImage image = blob(120, 60, 60, 3.0, -50.0);
  SurfOptions options;
  options.hessian_threshold = 10;
  std::vector<Feature> found = detect(image, options);
  ASSERT_FALSE(found.empty());
  EXPECT_EQ(found.front().laplacian, -1);
}

GrayImage oxford(const char* name) {
  return read_gray_image(std::string(SEMTWIN_TEST_DATA_DIR "/oxford/") + name);
}

TEST(FastHessian, RoiGivesExactlyTheFullImageFeaturesInside) {
  GrayImage image = oxford("graf/img1.png");
  SurfOptions options;
  options.upright = true;
  std::vector<Feature> all = detect(image, options);
  options.roi = {213, 157, 301, 222};
  std::vector<Feature> inside = detect(image, options);
  std::vector<Feature> expected;
  for (const Feature& f : all) {
    const long px = std::lround(f.x), py = std::lround(f.y);
    if (px >= 213 && px < 514 && py >= 157 && py < 379) expected.push_back(f);
  }
  ASSERT_GT(expected.size(), 100u);
  ASSERT_EQ(inside.size(), expected.size());
  for (std::size_t k = 0; k < inside.size(); ++k) {
    EXPECT_EQ(inside[k].x, expected[k].x);
    EXPECT_EQ(inside[k].y, expected[k].y);
    EXPECT_EQ(inside[k].scale, expected[k].scale);
  }
}

TEST(FastHessian, MaskKeepsOnlyMarkedFeatures) {
  GrayImage image = oxford("boat/img1.png");
  std::vector<std::uint8_t> mask(static_cast<std::size_t>(image.width()) * image.height(), 0);
  for (int y = 0; y < image.height(); ++y)
    for (int x = 0; x < image.width() / 2; ++x) mask[y * image.width() + x] = 1;
  SurfOptions options;
  options.upright = true;
  const std::size_t all = detect(image, options).size();
  options.mask = mask.data();
  std::vector<Feature> left = detect(image, options);
  EXPECT_GT(left.size(), all / 4);
  EXPECT_LT(left.size(), all * 3 / 4);
  for (const Feature& f : left) EXPECT_LT(std::lround(f.x), image.width() / 2);
}

TEST(FastHessian, HigherThresholdKeepsTheStrongerSubset) {
  GrayImage image = oxford("boat/img1.png");
  SurfOptions options;
  options.upright = true;
  std::vector<Feature> low = detect(image, options);
  options.hessian_threshold = 2000;
  std::vector<Feature> high = detect(image, options);
  ASSERT_LT(high.size(), low.size());
  for (std::size_t k = 0; k < high.size(); ++k) {
    EXPECT_GT(high[k].response, 2000.0f);
    EXPECT_EQ(high[k].x, low[k].x);  // sorted by response: the strong ones come first in both
  }
}

TEST(FastHessian, RefusesBadOptionsAndTinyImages) {
  GrayImage image(64, 64, 10.0f);
  SurfOptions o;
  o.octaves = 0;
  EXPECT_THROW(detect(image, o), InvalidInput);
  o = {};
  o.layers = 2;
  EXPECT_THROW(detect(image, o), InvalidInput);
  o = {};
  o.hessian_threshold = std::nan("");
  EXPECT_THROW(detect(image, o), InvalidInput);
  o = {};
  o.roi = {60, 0, 10, 10};
  EXPECT_THROW(detect(image, o), InvalidInput);
  EXPECT_THROW(detect(GrayImage(1, 1), {}), InvalidInput);
  EXPECT_THROW(detect(GrayImage(8, 100), {}), InvalidInput);
  EXPECT_TRUE(detect(GrayImage(12, 12, 3.0f), {}).empty());  // fits the filter, finds nothing
}

}  // namespace
}  // namespace semtwin
