// Per-frame cost of architecture A (features, matching, filters, pose, corner alignment, inverse
// kinematics; no render), single-threaded, on 604x576 frames of the reference set-up drawn by the
// test renderer, and where the time goes. Run: build/native/src/mapping/mapping_benchmark
#include <benchmark/benchmark.h>

#include "kinematics/inverse_kinematics.hpp"
#include "mapping/frame_mapper.hpp"
#include "mapping/test_drawing.hpp"

namespace semtwin::mapping {
namespace {

// The reference set-up as the tests draw it; frames and map at 2 grey levels of noise, drawn on a
// 4x finer grid.
struct Scene {
  testing::DrawnRig rig;
  const Setup& setup = rig.setup;
  const KinematicTree& tree = rig.tree;
  const MarkerModel& marker = rig.marker;
  const geometry::Camera& camera = rig.camera;
  geometry::Pose pose(const Configuration& q) const { return rig.camera_from_marker(q); }
  GrayImage frame(const Configuration& q, unsigned seed) const { return rig.frame(q, 2.0, seed, 4); }
  ReferenceMap map() const { return rig.map_at(tree.home(), 2.0, 99, 4); }
};

const Scene& scene() {
  static const Scene s;
  return s;
}

// Tracking: each frame the stage has moved a little (2 um in x); the mapper follows.
void BM_FrameTracking(benchmark::State& state) {
  const Scene& s = scene();
  FrameMapper mapper(s.setup, s.map(), s.tree.home());
  std::vector<GrayImage> frames;
  for (int i = 0; i < 8; ++i)
    frames.push_back(s.frame(s.tree.quantised(s.tree.with(s.tree.home(), {{"stage.x", 12.5 + 0.002 * i}})), i + 1));
  mapper.process(frames[0]);
  std::size_t i = 0;
  int lost = 0;
  for (auto _ : state) {
    const FrameResult r = mapper.process(frames[++i % frames.size()]);
    lost += r.status == FrameStatus::lost;
    benchmark::DoNotOptimize(r.joints.data());
  }
  state.counters["lost"] = lost;
  state.counters["Hz"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_FrameTracking)->Unit(benchmark::kMillisecond);

// Where the time goes: SURF over the whole frame and over the tracking region of interest.
void BM_SurfWholeFrame(benchmark::State& state) {
  const GrayImage f = scene().frame(scene().tree.home(), 3);
  for (auto _ : state) benchmark::DoNotOptimize(detect_and_describe(f, SurfOptions{}).features.data());
}
BENCHMARK(BM_SurfWholeFrame)->Unit(benchmark::kMillisecond);

void BM_SurfTrackingRegion(benchmark::State& state) {
  const GrayImage f = scene().frame(scene().tree.home(), 3);
  SurfOptions o;
  o.roi = {200, 180, 200, 200};  // the marker's predicted outline and its margin
  for (auto _ : state) benchmark::DoNotOptimize(detect_and_describe(f, o).features.data());
}
BENCHMARK(BM_SurfTrackingRegion)->Unit(benchmark::kMillisecond);

void BM_CornerAlignment(benchmark::State& state) {
  const Scene& s = scene();
  const ReferenceMap map = s.map();
  const GrayImage f = s.frame(s.tree.home(), 4);
  const auto corners = s.marker.visible_corners(s.camera, map.camera_from_marker);
  for (auto _ : state)
    for (const Eigen::Vector3d& c : corners) {
      const Eigen::Vector3d x = map.camera_from_marker * c;
      const Eigen::Vector2d px = s.camera.pixel({x.x() / x.z(), x.y() / x.z()});
      benchmark::DoNotOptimize(align_patch(map.image, px, f, px + Eigen::Vector2d(0.4, -0.3)));
    }
  state.counters["corners"] = double(corners.size());
}
BENCHMARK(BM_CornerAlignment)->Unit(benchmark::kMillisecond);

// The photometric step from a pose 0.3 px off (what the corner step leaves), on the next frame;
// range(0) brightness bands for the noise weights (1: one noise level for all, the peer).
void BM_PhotometricAlignment(benchmark::State& state) {
  const Scene& s = scene();
  const ReferenceMap map = s.map();
  const Configuration q = s.tree.quantised(s.tree.with(s.tree.home(), {{"stage.x", 12.504}}));
  const GrayImage f = s.frame(q, 5);
  geometry::Pose start = s.pose(q);
  start.t.x() += 0.03;
  PhotometricOptions o;
  o.frame_response = s.setup.camera.response;
  o.noise_bands.bands = static_cast<int>(state.range(0));
  o.response_exponent = state.range(1) != 0;  // the camera's exponent fitted, or held at the set-up's
  int iterations = 0;
  for (auto _ : state) {
    const PhotometricAlignment a = align_marker_surface(map.surface, f, s.camera, start, o);
    iterations = a.iterations;
    benchmark::DoNotOptimize(a.pose.t.data());
  }
  state.counters["pixels"] = double(map.surface.size());
  state.counters["iterations"] = iterations;
}
// Args: noise bands, the response exponent fitted (1) or held (0).
BENCHMARK(BM_PhotometricAlignment)
    ->Args({NoiseBandsOptions{}.bands, 1})
    ->Args({NoiseBandsOptions{}.bands, 0})
    ->Args({1, 1})
    ->Args({1, 0})
    ->Unit(benchmark::kMillisecond);

void BM_StageInverseKinematics(benchmark::State& state) {
  const Scene& s = scene();
  const Configuration q = s.tree.quantised(s.tree.with(s.tree.home(), {{"stage.x", 13}, {"stage.rz", 20}}));
  const Eigen::Isometry3d target = s.tree.chamber_from_frame("marker", q);
  const std::vector<std::string> joints = s.tree.joints_moving("marker");
  for (auto _ : state)
    benchmark::DoNotOptimize(solve_inverse_kinematics(s.tree, "marker", target, joints, s.tree.home()).q.data());
}
BENCHMARK(BM_StageInverseKinematics)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace semtwin::mapping

BENCHMARK_MAIN();
