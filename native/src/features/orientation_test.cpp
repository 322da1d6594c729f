#include "features/orientation.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "features/surf.hpp"

namespace semtwin {
namespace {

GrayImage oxford(const char* name) {
  return read_gray_image(std::string(SEMTWIN_TEST_DATA_DIR "/oxford/") + name);
}

// Turned a quarter clockwise on screen: pixel (x, y) goes to (h - 1 - y, x), a direction's angle
// grows by 90 degrees.
GrayImage quarter_turn(const GrayImage& in) {
  GrayImage out(in.height(), in.width());
  for (int y = 0; y < in.height(); ++y)
    for (int x = 0; x < in.width(); ++x) out.at(in.height() - 1 - y, x) = in.at(x, y);
  return out;
}

double angle_difference(double a, double b) {
  double d = std::fmod(a - b + 540.0, 360.0) - 180.0;
  return std::abs(d);
}

TEST(Orientation, ARampPointsUpItsGradient) {
  // Brightness rising along direction 30 degrees: the dominant orientation is 30 degrees.
  GrayImage image(101, 101);
  const double a = 30.0 * M_PI / 180.0;
  for (int y = 0; y < 101; ++y)
    for (int x = 0; x < 101; ++x) image.at(x, y) = static_cast<float>(100 + std::cos(a) * x + std::sin(a) * y);
  IntegralImage integral(image, 6);
  EXPECT_NEAR(dominant_orientation(integral, 50, 50, 2.0), 30.0, 1.5);
}

TEST(Orientation, FollowsAQuarterTurnOfARealImage) {
  // 849 x 673: both sides minus one divisible by 8, so the turn maps every octave's sampling grid
  // onto itself and the detections correspond exactly.
  GrayImage boat = oxford("boat/img1.png");
  GrayImage image(849, 673);
  for (int y = 0; y < 673; ++y)
    for (int x = 0; x < 849; ++x) image.at(x, y) = boat.at(x, y);
  GrayImage turned = quarter_turn(image);
  std::vector<Feature> a = detect(image), b = detect(turned);
  int paired = 0, agree = 0;
  for (const Feature& f : a) {
    // Where f lands in the turned image.
    const double x = image.height() - 1 - f.y, y = f.x;
    for (const Feature& g : b) {
      if (std::abs(g.x - x) < 0.05 && std::abs(g.y - y) < 0.05 && std::abs(g.scale - f.scale) < 0.01) {
        ++paired;
        if (angle_difference(g.angle, f.angle + 90.0) < 3.0) ++agree;
        break;
      }
    }
  }
  ASSERT_GT(paired, static_cast<int>(a.size() * 0.9));
  EXPECT_GT(agree, paired * 0.97) << agree << " of " << paired;
}

}  // namespace
}  // namespace semtwin
