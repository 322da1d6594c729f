#include "mapping/photometric_step.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Dense>

#include "mapping/photometric_normal_equations.hpp"
#include "mapping/photometric_test_scene.hpp"

namespace semtwin::mapping::photometric {
namespace {

using testing::PhotometricProblem;
using testing::PhotometricScene;

// One iteration as align_marker_surface runs it: the terms, their weights and scale, the normal
// equations with the priors, the step solved and applied. Returns apply_step's convergence;
// `rms` is the fit's RMS before the step.
struct Iteration {
  NoiseBands bands;
  MedianFinder median;
  std::vector<double> factor, magnitude;
  Eigen::MatrixXd normal;
  Eigen::VectorXd gradient, step;
  double rms = 0;

  bool run(PhotometricProblem& p) {
    p.linearise();
    const double sigma = weighted_scale(p.components, p.options, bands, median, factor, magnitude, p.terms);
    const double huber = p.options.huber_k * sigma;
    PhotometricNormalEquations sums;
    sums.add(p.terms.rows.data(), p.terms.used.data(), p.surface.size(),
             PixelGroups{p.components.firsts().data(), p.components.groups().data(), p.terms.component.data()}, huber);
    sums.assemble(p.surface.groups, normal, gradient);
    add_priors(p.model, *p.frame, p.options, sigma, normal, gradient);
    rms = fit_rms(p.terms, huber);
    step = solve_step(p.model, p.bounds, p.options.anisotropic_blur, p.options.gain_gradient, p.frame->fitted, normal,
                      gradient);
    return apply_step(step, p.surface, p.camera, p.bounds, p.options, *p.frame, p.model);
  }
};

TEST(PhotometricStep, GaussNewtonMovesAnOffPoseToTheTruth) {
  // Started at the reference pose, the frame taken 50 um and 0.1 deg from it: the first step
  // removes most of the offset, the misfit falls (and stays within 2 % once settled: the blur and
  // the robust weights still move), and the iteration settles at the truth.
  const PhotometricScene s;
  const geometry::Pose truth = s.moved(0.05, 0.1);
  PhotometricProblem p(s, s.capture(truth, 0.7, 0.002), s.reference, testing::gamma_camera());
  auto across = [&](const geometry::Pose& pose) { return (pose.t - truth.t).head<2>().norm(); };
  const double start = across(p.model.pose);
  ASSERT_GT(start, 0.02);
  Iteration it;
  std::vector<double> rms;
  bool converged = false;
  for (int k = 0; k < 30 && !converged; ++k) {
    converged = it.run(p);
    rms.push_back(it.rms);
    ASSERT_TRUE(it.step.allFinite());
    if (k == 0) EXPECT_LT(across(p.model.pose), 0.3 * start);
  }
  ASSERT_TRUE(converged);
  ASSERT_GE(rms.size(), 3u);
  EXPECT_LT(rms.back(), 0.5 * rms.front());
  for (std::size_t k = 1; k < rms.size(); ++k) EXPECT_LE(rms[k], 1.02 * rms[k - 1]) << "step " << k;
  EXPECT_LT(across(p.model.pose), 0.003);
  EXPECT_LT(geometry::rotation_angle_deg(p.model.pose.R, truth.R), 0.05);
  EXPECT_NEAR(p.model.gain.maxCoeff(), 0.8, 0.05);
}

// A symmetric positive definite system over the dense parameters and `groups` gains.
void random_system(int groups, Eigen::MatrixXd& normal, Eigen::VectorXd& gradient) {
  const int n = kDense + groups;
  const Eigen::MatrixXd a = Eigen::MatrixXd::Random(n + 4, n);
  normal = a.transpose() * a + Eigen::MatrixXd::Identity(n, n);
  gradient = Eigen::VectorXd::Random(n);
}

// The step with the parameters `held` at zero solves the rest of the system.
void expect_solves_the_rest(const Eigen::MatrixXd& normal, const Eigen::VectorXd& gradient,
                            const std::vector<int>& held, const Eigen::VectorXd& step) {
  std::vector<int> free;
  for (int i = 0; i < normal.rows(); ++i)
    if (std::find(held.begin(), held.end(), i) == held.end()) free.push_back(i);
  for (int i : held) EXPECT_EQ(step(i), 0.0) << "parameter " << i;
  Eigen::MatrixXd reduced(free.size(), free.size());
  Eigen::VectorXd rhs(free.size());
  for (std::size_t a = 0; a < free.size(); ++a) {
    rhs(a) = -gradient(free[a]);
    for (std::size_t b = 0; b < free.size(); ++b) reduced(a, b) = normal(free[a], free[b]);
  }
  const Eigen::VectorXd expected = reduced.ldlt().solve(rhs);
  for (std::size_t a = 0; a < free.size(); ++a) EXPECT_NEAR(step(free[a]), expected(a), 1e-9) << free[a];
}

TEST(PhotometricStep, TheSolveHoldsWhatIsSwitchedOffOrAtABound) {
  SurfaceModel model;
  model.gain = Eigen::VectorXd::Ones(3);
  model.variance = 1.0, model.anisotropy = 0.1, model.response = 0.1;
  ModelBounds bounds{3.0, 0.5};
  Eigen::MatrixXd normal, original;
  Eigen::VectorXd gradient, g0;
  random_system(3, original, g0);
  // Everything free: the full solution.
  normal = original, gradient = g0;
  expect_solves_the_rest(original, g0, {}, solve_step(model, bounds, true, true, true, normal, gradient));
  // Switched off: the anisotropy, the gain's map, the exponent.
  normal = original, gradient = g0;
  expect_solves_the_rest(original, g0, {kAnisotropy, kSlopeX, kSlopeY, kFalloff, kResponse},
                         solve_step(model, bounds, false, false, false, normal, gradient));
  // At a bound and pushed beyond it: held; pushed back inside: free.
  normal = original, gradient = g0;
  const Eigen::VectorXd free_step = solve_step(model, bounds, true, true, true, normal, gradient);
  SurfaceModel bounded = model;
  bounded.variance = free_step(kBlur) < 0 ? 0.0 : bounds.max_variance;
  bounded.anisotropy = free_step(kAnisotropy) < 0 ? -bounds.max_anisotropy : bounds.max_anisotropy;
  bounded.response = free_step(kResponse) < 0 ? -kMaxResponse : kMaxResponse;
  normal = original, gradient = g0;
  expect_solves_the_rest(original, g0, {kBlur, kAnisotropy, kResponse},
                         solve_step(bounded, bounds, true, true, true, normal, gradient));
  bounded.variance = free_step(kBlur) < 0 ? bounds.max_variance : 0.0;
  bounded.anisotropy = 0, bounded.response = 0;
  normal = original, gradient = g0;
  expect_solves_the_rest(original, g0, {}, solve_step(bounded, bounds, true, true, true, normal, gradient));
}

TEST(PhotometricStep, TheStepKeepsTheModelWithinItsBounds) {
  const PhotometricScene s;
  PhotometricProblem p(s, s.capture(s.reference, 0.7, 0.002), s.reference, testing::gamma_camera());
  const int n = kDense + p.surface.groups;
  // No step: converged, nothing moved.
  const SurfaceModel before = p.model;
  EXPECT_TRUE(apply_step(Eigen::VectorXd::Zero(n), p.surface, p.camera, p.bounds, p.options, *p.frame, p.model));
  EXPECT_EQ(p.model.pose.t, before.pose.t);
  EXPECT_EQ(p.model.variance, before.variance);
  // A long step: the blur and anisotropy clamped to their bounds, the exponent moved by at most
  // kMaxResponseStep (and the frame with it), the rest by the step; not converged.
  Eigen::VectorXd step = Eigen::VectorXd::Zero(n);
  step(3) = 0.01, step(kBlur) = 100, step(kAnisotropy) = -100, step(kResponse) = 0.3, step(kOffset) = 0.01;
  step(kDense) = 0.1;
  const cv::Mat frame_before = p.frame->image.clone();
  EXPECT_FALSE(apply_step(step, p.surface, p.camera, p.bounds, p.options, *p.frame, p.model));
  EXPECT_NEAR(p.model.pose.t.x(), before.pose.t.x() + 0.01, 1e-12);
  EXPECT_EQ(p.model.variance, p.bounds.max_variance);
  EXPECT_EQ(p.model.anisotropy, -p.bounds.max_anisotropy);
  EXPECT_NEAR(p.model.response, before.response + kMaxResponseStep, 1e-12);
  EXPECT_GT(cv::norm(p.frame->image, frame_before, cv::NORM_INF), 0.0);
  EXPECT_NEAR(p.model.offset, before.offset + 0.01, 1e-12);
  EXPECT_NEAR(p.model.gain[0], before.gain[0] + 0.1, 1e-12);
  EXPECT_EQ(p.model.gain[1], before.gain[1]);
  // A pose step that moves no pixel by tolerance_px converges; one that moves them does not.
  step.setZero();
  step(5) = 1e-6;
  EXPECT_TRUE(apply_step(step, p.surface, p.camera, p.bounds, p.options, *p.frame, p.model));
  step(5) = 0.05;
  EXPECT_FALSE(apply_step(step, p.surface, p.camera, p.bounds, p.options, *p.frame, p.model));
}

TEST(PhotometricStep, ThePriorsTouchOnlyTheirOwnParameters) {
  const PhotometricScene s;
  PhotometricProblem p(s, s.capture(s.reference, 0.7, 0.002), s.reference, testing::gamma_camera());
  ASSERT_TRUE(p.frame->fitted);
  const int groups = p.surface.groups, n = kDense + groups;
  Eigen::MatrixXd normal, original;
  Eigen::VectorXd gradient, g0;
  random_system(groups, original, g0);
  p.model.response = p.frame->prior + 0.2;
  p.model.gain(0) += 0.3;
  normal = original, gradient = g0;
  const double sigma = 0.01;
  add_priors(p.model, *p.frame, p.options, sigma, normal, gradient);
  const Eigen::MatrixXd change = normal - original;
  for (int a = 0; a < n; ++a)
    for (int b = 0; b < n; ++b)
      if (a != b) EXPECT_EQ(change(a, b), 0.0) << a << ", " << b;
  for (int a = 0; a < 6 + 3; ++a) EXPECT_EQ(change(a, a), 0.0) << a;  // the pose, blur, anisotropy, offset
  for (int a : {kSlopeX, kSlopeY, kFalloff}) EXPECT_GT(change(a, a), 0.0) << a;
  // The exponent's prior: sigma^2 / prior_sigma^2, pulling it back to its start.
  const double weight = sigma * sigma / (p.options.response_prior_sigma * p.options.response_prior_sigma);
  EXPECT_NEAR(change(kResponse, kResponse), weight, 1e-15);
  EXPECT_NEAR(gradient(kResponse) - g0(kResponse), weight * 0.2, 1e-12);
  // The gains are pulled towards their mean: the raised one down.
  EXPECT_GT(gradient(kDense) - g0(kDense), 0.0);
  EXPECT_LT(gradient(kDense + 1) - g0(kDense + 1), 0.0);
}

TEST(PhotometricStep, TheScaleIsTheMedianAbsoluteResidualAndTheRmsItsHuberMean) {
  const PhotometricScene s;
  PhotometricOptions options = testing::gamma_camera();
  options.noise_bands.bands = 1;  // one noise level: every weight 1
  PhotometricProblem p(s, s.capture(s.moved(0.02, 0.05), 0.7, 0.004), s.reference, options);
  p.linearise();
  const PixelTerms raw = p.terms;
  NoiseBands bands;
  MedianFinder median;
  std::vector<double> factor, magnitude;
  const double sigma = weighted_scale(p.components, p.options, bands, median, factor, magnitude, p.terms);
  std::vector<double> a;
  for (std::size_t i = 0; i < raw.used.size(); ++i)
    if (raw.used[i]) a.push_back(std::abs(raw.raw_residual[i]));
  std::nth_element(a.begin(), a.begin() + a.size() / 2, a.end());
  EXPECT_DOUBLE_EQ(sigma, 1.4826 * a[a.size() / 2]);
  for (std::size_t i = 0; i < raw.used.size(); ++i) EXPECT_EQ(p.terms.rows[i].residual, raw.rows[i].residual);
  // With a threshold above every residual the RMS is the plain one; below, the outliers count less.
  double squares = 0;
  for (std::size_t i = 0; i < raw.used.size(); ++i)
    if (raw.used[i]) squares += raw.raw_residual[i] * raw.raw_residual[i];
  EXPECT_NEAR(fit_rms(p.terms, 1e9), std::sqrt(squares / p.terms.count), 1e-12);
  EXPECT_LT(fit_rms(p.terms, sigma), fit_rms(p.terms, 1e9));
  // With the bands, each row is scaled by its band's factor, and the scale is of the scaled rows.
  PhotometricProblem q(s, s.capture(s.moved(0.02, 0.05), 0.7, 0.004), s.reference, testing::gamma_camera());
  q.linearise();
  const double banded = weighted_scale(q.components, q.options, bands, median, factor, magnitude, q.terms);
  int scaled = 0;
  for (std::size_t i = 0; i < raw.used.size(); ++i) {
    if (!q.terms.used[i]) continue;
    EXPECT_NEAR(q.terms.rows[i].residual, factor[i] * q.terms.raw_residual[i], 1e-15);
    scaled += factor[i] != 1.0;
  }
  EXPECT_GT(scaled, 0);
  EXPECT_GT(banded, 0.0);
}

}  // namespace
}  // namespace semtwin::mapping::photometric
