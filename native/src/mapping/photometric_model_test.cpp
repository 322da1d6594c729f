#include "mapping/photometric_model.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

#include "geometry/pose.hpp"
#include "mapping/bicubic_sampling.hpp"
#include "mapping/photometric_test_scene.hpp"

namespace semtwin::mapping::photometric {
namespace {

using testing::PhotometricProblem;
using testing::PhotometricScene;

TEST(PhotometricModel, TheModelStartsWithinItsBounds) {
  MarkerSurface surface;
  surface.levels = 13, surface.blur_step_px2 = 0.25, surface.smoothing_sigma_px = 1;
  PhotometricOptions options;
  options.max_anisotropy_px2 = 0.5;
  ModelBounds bounds = model_bounds(surface, options, true);
  EXPECT_EQ(bounds.max_variance, 3.0);  // the widest template level
  EXPECT_EQ(bounds.max_anisotropy, 0.5);
  EXPECT_EQ(model_bounds(surface, options, false).max_anisotropy, 0.0);
  options.max_anisotropy_px2 = -1;
  EXPECT_EQ(model_bounds(surface, options, true).max_anisotropy, 0.0);
  // Starts beyond the bounds start at them; the exponent is the frame's start.
  options.max_anisotropy_px2 = 0.5;
  options.initial_blur_px = 2.5;  // 6.25 px^2, beyond the template's 3
  options.initial_anisotropy_px2 = -0.8;
  const cv::Mat flat(20, 20, CV_32F, cv::Scalar(0.5));
  FrameWindow w;
  w.x1 = w.y1 = 20;
  PhotometricOptions fixed = options;
  fixed.initial_response_exponent = 1.2;
  const ResponseFrame frame(testing::to_gray(flat * 255), w, surface, fixed);
  const geometry::Pose pose{Eigen::Matrix3d::Identity(), Eigen::Vector3d(1, 2, 100)};
  const SurfaceModel model = starting_model(pose, bounds, frame, options, 4);
  EXPECT_EQ(model.pose.t, pose.t);
  EXPECT_EQ(model.variance, 3.0);
  EXPECT_EQ(model.anisotropy, -0.5);
  EXPECT_NEAR(model.response, 0.2, 1e-12);
  EXPECT_EQ(model.gain.size(), 4);
  EXPECT_EQ(model.offset, 0.0);
  EXPECT_EQ(model.slope_x, 0.0);
  EXPECT_EQ(model.falloff, 0.0);
}

TEST(PhotometricModel, TheInitialBrightnessIsTheFramesGainAndBlackLevel) {
  // The scene's camera records 0.8 of the radiance over a black level of 0.03 (linear); at the
  // true pose and about the true blur the least-squares fit finds them.
  const PhotometricScene s;
  PhotometricProblem p(s, s.capture(s.reference, 0.7, 0.002), s.reference, testing::gamma_camera());
  ASSERT_EQ(static_cast<int>(p.model.gain.size()), p.surface.groups);
  for (int g = 0; g < p.surface.groups; ++g) EXPECT_EQ(p.model.gain[g], p.model.gain[0]);  // one for all
  EXPECT_NEAR(p.model.gain[0], 0.8, 0.04);
  EXPECT_NEAR(p.model.offset, 0.03, 0.01);
  // Too few pixels in the frame, and a template without contrast, are refused.
  PhotometricOptions strict = p.options;
  strict.min_pixels = static_cast<int>(p.surface.size()) + 1;
  SurfaceModel model = p.model;
  EXPECT_NE(initial_brightness(p.components, p.frame->image, p.window, p.surface.size(), strict, model).find("only"),
            std::string::npos);
  MarkerSurface flat = p.surface;
  std::fill(flat.values.begin(), flat.values.end(), 0.5f);
  std::fill(flat.active.begin(), flat.active.end(), 1u);  // one group: the same value everywhere
  SurfaceComponents flat_components(flat, false);
  EXPECT_EQ(initial_brightness(flat_components, p.frame->image, p.window, flat.size(), p.options, model),
            "the reference's marker has no contrast");
}

// The model moved by h along parameter `index` (the pose as R <- exp(w) R, t <- t + v).
void perturb(PhotometricProblem& p, int index, double h) {
  SurfaceModel& m = p.model;
  if (index < 3) {
    Eigen::Vector3d w = Eigen::Vector3d::Zero();
    w[index] = h;
    m.pose.R = geometry::rotation_from_vector(w) * m.pose.R;
  } else if (index < 6) {
    m.pose.t[index - 3] += h;
  } else if (index == kBlur) {
    m.variance += h;
  } else if (index == kAnisotropy) {
    m.anisotropy += h;
  } else if (index == kOffset) {
    m.offset += h;
  } else if (index == kSlopeX) {
    m.slope_x += h;
  } else if (index == kSlopeY) {
    m.slope_y += h;
  } else if (index == kFalloff) {
    m.falloff += h;
  } else if (index == kResponse) {
    p.frame->update(m.response, m.response + h);
    m.response += h;
  } else {
    m.gain[index - kDense] += h;
  }
}

TEST(PhotometricModel, TheJacobianIsTheResidualsDerivative) {
  // Away from the truth, with every part of the model in play, each column of the Jacobian
  // against central differences of the residuals. A camera without distortion, at no anisotropy:
  // the two terms the Jacobian leaves out (photometric_model.hpp) are zero there.
  const PhotometricScene s;
  PhotometricProblem p(s, s.capture(s.moved(0.05, 0.1), 1.0, 0.002, 3, 0.8, 0.1), s.reference,
                       testing::gamma_camera());
  p.model.variance = 0.9;  // between the template's levels
  p.model.slope_x = 0.05, p.model.slope_y = -0.03, p.model.falloff = 0.02;
  p.model.response = 0.05;
  p.frame->update(p.frame->prior, p.model.response);
  ASSERT_TRUE(p.frame->fitted);
  p.linearise();
  ASSERT_GT(p.terms.count, 500);
  const PixelTerms at = p.terms;
  const SurfaceModel model = p.model;
  const int parameters = kDense + p.surface.groups;
  for (int index = 0; index < parameters; ++index) {
    const double h = index < 3 ? 1e-4 : 1e-3;
    auto restore = [&] {
      p.frame->update(p.model.response, model.response);
      p.model = model;
    };
    perturb(p, index, h);
    p.linearise();
    const PixelTerms up = p.terms;
    restore();
    perturb(p, index, -h);
    p.linearise();
    const PixelTerms down = p.terms;
    restore();
    double error = 0, size = 0;
    for (std::size_t i = 0; i < p.surface.size(); ++i) {
      if (!at.used[i] || !up.used[i] || !down.used[i]) continue;
      const double numeric = (up.raw_residual[i] - down.raw_residual[i]) / (2 * h);
      double analytic = 0;
      if (index < kDense) {
        analytic = at.rows[i].jacobian[index];
      } else {
        for (int e = p.components.first(i); e < p.components.first(i + 1); ++e)
          if (p.components.group(e) == index - kDense) analytic = -at.component[e];
      }
      error += (numeric - analytic) * (numeric - analytic);
      size += analytic * analytic;
    }
    // Float samples of the frame and the template set the floor of the differences (2e-3 here).
    EXPECT_GT(size, 0) << "parameter " << index;
    EXPECT_LT(std::sqrt(error / size), 0.01) << "parameter " << index;
  }
}

TEST(PhotometricModel, TheResidualIsTheFrameLessTheModel) {
  const PhotometricScene s;
  PhotometricProblem p(s, s.capture(s.reference, 0.7, 0.002), s.reference, testing::gamma_camera());
  p.model.slope_x = 0.1, p.model.falloff = -0.05, p.model.anisotropy = 0.05;
  p.linearise();
  int used = 0;
  for (std::size_t i = 0; i < p.surface.size(); ++i) {
    if (!p.terms.used[i]) continue;
    ++used;
    const Eigen::Vector3d c = p.model.pose * p.surface.marker_xyz[i];
    const double x = p.terms.pixels[i].x() - p.window.x0, y = p.terms.pixels[i].y() - p.window.y0;
    float f;
    ASSERT_TRUE(sample(p.frame->image, x, y, f));
    EXPECT_LT((p.terms.points[i] - c).norm(), 1e-12);
    double shade = 0;
    for (int e = p.components.first(i); e < p.components.first(i + 1); ++e) {
      const Component k = p.components.at(e);
      shade += p.model.gain[p.components.group(e)] * (k.value + p.model.anisotropy * k.anisotropy);
    }
    const double model = p.model.offset + p.model.spread(p.map->across[i], p.map->radial[i]) * shade;
    EXPECT_NEAR(p.terms.brightness[i], model, 1e-12);
    EXPECT_NEAR(p.terms.raw_residual[i], f - model, 1e-6);
    EXPECT_EQ(p.terms.rows[i].residual, p.terms.raw_residual[i]);
    EXPECT_EQ(p.terms.rows[i].jacobian[kOffset], -1.0);
    for (int k = kDense; k < kPhotometricLanes; ++k) EXPECT_EQ(p.terms.rows[i].jacobian[k], 0.0);  // the padding
  }
  EXPECT_EQ(used, p.terms.count);
  EXPECT_GT(used, 500);
  // A pose that puts the marker half out of the window leaves those pixels out.
  p.model.pose.t.x() += 0.5 * (p.window.ux1 - p.window.ux0) * p.model.pose.t.z() / s.camera.fx;
  p.linearise();
  EXPECT_LT(p.terms.count, used * 3 / 4);
  EXPECT_GT(p.terms.count, 0);
}

}  // namespace
}  // namespace semtwin::mapping::photometric
