#include "mapping/render_loop.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "mapping/test_drawing.hpp"

namespace semtwin::mapping {
namespace {

// The loop's mechanics on drawn pictures, whose edges step by ~1/8 px: the corners' accuracy is
// what they can show; the photometric step is tested on its own (photometric_alignment_test) and
// on Cycles renders (tests/blender/test_mapping.py).
MapperOptions corners_only() {
  MapperOptions o;
  o.photometric = false;
  return o;
}

TEST(RenderLoop, RendersAtTheEstimateUntilThePoseSettles) {
  const testing::DrawnRig rig;  // the drawings: one encoding for render and frame
  const KinematicTree& tree = rig.tree;
  const Renderer draw = [&](const Configuration& q, int) { return rig.view(q, 0.0, 1); };
  const Configuration home = tree.home();
  const VirtualView reference = draw(home, 0);
  FrameMapper mapper(rig.setup, rig.map_of(reference, home), home, corners_only());
  const Configuration truth = tree.quantised(tree.with(home, {{"stage.x", 13.0}, {"stage.y", 12.2}, {"stage.rz", 4.5}}));
  const GrayImage frame = rig.frame(truth, 3.0, 7);
  const RenderLoopResult r = map_with_render_loop(mapper, frame, draw);
  ASSERT_NE(r.frame.status, FrameStatus::lost) << r.frame.message;
  EXPECT_GE(r.renders, 1);
  const double error_mm = (tree.chamber_from_frame("marker", r.frame.joints).translation() -
                           tree.chamber_from_frame("marker", truth).translation()).norm();
  std::cerr << "render loop: " << r.renders << " renders, reprojection";
  for (double p : r.reprojection_px) std::cerr << " " << p;
  std::cerr << " px, marker position error " << error_mm * 1000 << " um; joints - truth:";
  for (int j = 0; j < tree.dof(); ++j) std::cerr << " " << tree.joint(j).name << " " << r.frame.joints[j] - truth[j];
  std::cerr << "\n  camera-frame error " << (r.frame.camera_from_marker.t - rig.camera_from_marker(truth).t).transpose() * 1000 << " um, " << geometry::rotation_angle_deg(r.frame.camera_from_marker.R, rig.camera_from_marker(truth).R) << " deg, sigma xyz " << r.frame.covariance.diagonal().tail<3>().cwiseSqrt().transpose() * 1000 << " um, surface px " << r.frame.surface_pixels << " " << r.frame.photometric_message << "\n";
  // 14-80 um here depending on the drawing and on the first pose (drawings at 4x and 8x, LM
  // tolerances); one pass against the map at home is 0.1-0.25 mm off.
  EXPECT_LT(error_mm, 0.12);
  EXPECT_LE(r.frame.reprojection_px, r.reprojection_px.front());
  EXPECT_TRUE(mapper.configuration().isApprox(r.frame.joints));
}

// With the photometric step, passes are judged by its residual (the disparity between frame and
// render), and the pass against the render at the estimate beats the one against the map at home.
TEST(RenderLoop, KeepsThePassOfLeastPhotometricDisparity) {
  const testing::DrawnRig rig;  // the drawings: one encoding for render and frame
  const KinematicTree& tree = rig.tree;
  const Renderer draw = [&](const Configuration& q, int) { return rig.view(q, 0.0, 1); };
  const Configuration home = tree.home();
  const VirtualView reference = draw(home, 0);
  FrameMapper mapper(rig.setup, rig.map_of(reference, home), home);
  const Configuration truth = tree.quantised(tree.with(home, {{"stage.x", 12.9}, {"stage.rz", 3.0}}));
  const GrayImage frame = rig.frame(truth, 2.0, 7);
  const RenderLoopResult r = map_with_render_loop(mapper, frame, draw);
  ASSERT_NE(r.frame.status, FrameStatus::lost) << r.frame.message;
  ASSERT_GE(r.renders, 1);
  ASSERT_EQ(r.disparity.size(), r.reprojection_px.size());
  for (double d : r.disparity) EXPECT_TRUE(std::isfinite(d) && d > 0);
  EXPECT_EQ(r.frame.photometric_rms, *std::min_element(r.disparity.begin(), r.disparity.end()));
  EXPECT_LT(r.frame.photometric_rms, r.disparity.front());  // the render at the estimate fits better
  const double error_mm = (tree.chamber_from_frame("marker", r.frame.joints).translation() -
                           tree.chamber_from_frame("marker", truth).translation()).norm();
  EXPECT_LT(error_mm, 0.1);  // drawn edges step by 1/8 px: the drawing's limit, not the loop's
}

// Settled means the marker's pose, not just its origin: a tilt step barely moves the origin but
// turns the faces against the illuminator, so the twin must be rendered again.
TEST(RenderLoop, SettlesOnTheMarkersPoseNotItsOriginAlone) {
  const KinematicTree tree(load_setup(std::string(SEMTWIN_SOURCE_DIR) + "/scenes/hitachi_s4500.json"));
  const RenderLoopOptions options;
  const Configuration home = tree.home();
  EXPECT_TRUE(has_settled(tree, home, home, options));
  EXPECT_TRUE(has_settled(tree, home, tree.with(home, {{"stage.x", 12.5002}}), options));
  EXPECT_FALSE(has_settled(tree, home, tree.with(home, {{"stage.x", 12.502}}), options));
  const Configuration tilted = tree.with(home, {{"stage.tilt", 0.5}});
  const double origin_moved_mm = (tree.chamber_from_frame("marker", tilted).translation() -
                                  tree.chamber_from_frame("marker", home).translation()).norm();
  RenderLoopOptions loose = options;
  loose.settled_mm = 2 * origin_moved_mm + 1e-9;  // the origin alone would call it settled
  EXPECT_FALSE(has_settled(tree, home, tilted, loose));
  loose.settled_deg = 1.0;
  EXPECT_TRUE(has_settled(tree, home, tilted, loose));
}

// The loop stops once the estimate comes back to a configuration it has rendered. The frame is
// drawn as the twin draws (this tests the loop's bookkeeping, not accuracy): once the estimate is
// the truth, the render is the frame and the estimate stays.
TEST(RenderLoop, StopsWhenTheEstimateReturnsToARenderedConfiguration) {
  const testing::DrawnRig rig;  // the drawings: one encoding for render and frame
  const KinematicTree& tree = rig.tree;
  std::vector<Configuration> asked;
  const Renderer draw = [&](const Configuration& q, int) {
    asked.push_back(q);
    return rig.view(q, 0.0, 1);
  };
  const Configuration home = tree.home();
  const VirtualView reference = draw(home, 0);
  asked.clear();
  FrameMapper mapper(rig.setup, rig.map_of(reference, home), home);
  const Configuration truth = tree.quantised(tree.with(home, {{"stage.y", 12.8}, {"stage.tilt", 2.0}}));
  const GrayImage frame = rig.frame(truth, 0.0, 1);
  RenderLoopOptions options;
  options.max_renders = 12;
  const RenderLoopResult r = map_with_render_loop(mapper, frame, draw, options);
  ASSERT_NE(r.frame.status, FrameStatus::lost) << r.frame.message;
  ASSERT_EQ(static_cast<int>(asked.size()), r.renders);
  ASSERT_GE(r.renders, 1);
  EXPECT_LT(r.renders, options.max_renders);  // it settled before the renders ran out
  // Each render was of a configuration not rendered before.
  for (std::size_t i = 1; i < asked.size(); ++i)
    for (std::size_t j = 0; j < i; ++j) EXPECT_FALSE(has_settled(tree, asked[j], asked[i], options)) << i << " " << j;
}

// Once the search has ended, the best pass's view is rendered again with other seeds and the
// frame matched against their mean: a render's own noise is what the photometric step fits
// last, so the residual falls and the estimate comes from the refined view.
TEST(RenderLoop, RefinesTheBestViewWithMoreTakesOfItsNoise) {
  const testing::DrawnRig rig;  // the drawings: one encoding for render and frame
  const KinematicTree& tree = rig.tree;
  std::vector<std::pair<Configuration, int>> asked;
  const Renderer noisy = [&](const Configuration& q, int take) {  // a render's noise: its own per take
    asked.emplace_back(q, take);
    return rig.view(q, 6.0, 100 + take);
  };
  const Configuration home = tree.home();
  const VirtualView reference = noisy(home, 0);
  const Configuration truth = tree.quantised(tree.with(home, {{"stage.x", 12.9}, {"stage.rz", 3.0}}));
  const GrayImage frame = rig.frame(truth, 1.0, 7);
  auto run = [&](int takes) {
    FrameMapper mapper(rig.setup, rig.map_of(reference, home), home);
    RenderLoopOptions options;
    options.settled_takes = takes;
    asked.clear();
    const RenderLoopResult r = map_with_render_loop(mapper, frame, noisy, options);
    EXPECT_TRUE(mapper.configuration().isApprox(r.frame.joints));
    return r;
  };
  const RenderLoopResult plain = run(0);
  ASSERT_NE(plain.frame.status, FrameStatus::lost) << plain.frame.message;
  EXPECT_EQ(plain.takes, 0);
  for (const auto& [q, take] : asked) EXPECT_EQ(take, 0);

  const int takes = 8;
  const RenderLoopResult refined = run(takes);
  ASSERT_NE(refined.frame.status, FrameStatus::lost) << refined.frame.message;
  EXPECT_EQ(refined.renders, plain.renders);  // the same search...
  EXPECT_EQ(refined.takes, takes);            // ...then the takes, of one configuration, each once
  ASSERT_EQ(static_cast<int>(asked.size()), refined.renders + takes);
  const Configuration& refined_at = asked[refined.renders].first;
  for (int k = 0; k < takes; ++k) {
    EXPECT_EQ(asked[refined.renders + k].second, k + 1);
    EXPECT_TRUE(asked[refined.renders + k].first.isApprox(refined_at));
  }
  EXPECT_TRUE(std::any_of(asked.begin(), asked.begin() + refined.renders,
                          [&](const auto& a) { return a.second == 0 && a.first.isApprox(refined_at); }));
  // The refined pass is the last and the one kept; against 6 grey levels of render noise (the
  // frame's 1), nine takes leave a third of it, which the residual shows.
  ASSERT_EQ(refined.disparity.size(), plain.disparity.size() + 1);
  EXPECT_EQ(refined.frame.photometric_rms, refined.disparity.back());
  EXPECT_LT(refined.frame.photometric_rms, 0.7 * plain.frame.photometric_rms);
  std::cerr << "photometric rms " << plain.frame.photometric_rms << " -> " << refined.frame.photometric_rms << "\n";
}

}  // namespace
}  // namespace semtwin::mapping
