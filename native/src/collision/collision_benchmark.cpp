// Timing of the collision world on the reference set-up: what the twin does every camera frame
// (pose the world, find colliding pairs, proximity warnings and every moving body's clearance), each
// part alone, and motion limiting. Run: build/native/src/collision/collision_benchmark
#include <benchmark/benchmark.h>

#include "collision/collision_world.hpp"
#include "collision/motion_limit.hpp"

namespace semtwin {
namespace {

const std::string kReference = std::string(SEMTWIN_SOURCE_DIR) + "/scenes/hitachi_s4500.json";

const CollisionWorld& world() {
  static const CollisionWorld w(load_setup(kReference));
  return w;
}

// A working configuration: probes lifted just above the marker, stage moved off centre and tilted.
Configuration working() {
  const KinematicTree& k = world().kinematics();
  return k.with(k.home(), {{"left.b", -0.5}, {"right.b", -1}, {"right.c", 4}, {"stage.x", 10}, {"stage.tilt", 10}, {"stage.z", 12}});
}

void FullSceneQuery(benchmark::State& state) {
  const CollisionWorld& w = world();
  const Configuration q = working();
  std::size_t found = 0;
  for (auto _ : state) {
    const CollisionWorld::State s = w.pose(q);
    found += w.colliding_pairs(s).size() + w.warnings(s).size() + w.clearances(s).size();
    benchmark::DoNotOptimize(found);
  }
}
BENCHMARK(FullSceneQuery)->Unit(benchmark::kMicrosecond);

void Pose(benchmark::State& state) {
  const Configuration q = working();
  for (auto _ : state) benchmark::DoNotOptimize(world().pose(q));
}
BENCHMARK(Pose)->Unit(benchmark::kMicrosecond);

void CollidingPairs(benchmark::State& state) {
  const CollisionWorld::State s = world().pose(working());
  for (auto _ : state) benchmark::DoNotOptimize(world().colliding_pairs(s));
}
BENCHMARK(CollidingPairs)->Unit(benchmark::kMicrosecond);

void Warnings(benchmark::State& state) {
  const CollisionWorld::State s = world().pose(working());
  for (auto _ : state) benchmark::DoNotOptimize(world().warnings(s));
}
BENCHMARK(Warnings)->Unit(benchmark::kMicrosecond);

void Clearances(benchmark::State& state) {
  const CollisionWorld::State s = world().pose(working());
  for (auto _ : state) benchmark::DoNotOptimize(world().clearances(s));
}
BENCHMARK(Clearances)->Unit(benchmark::kMicrosecond);

// Every checked pair's distance and closest points, no pruning by threshold.
void AllPairDistances(benchmark::State& state) {
  const CollisionWorld::State s = world().pose(working());
  for (auto _ : state) benchmark::DoNotOptimize(world().distances_below(std::numeric_limits<double>::infinity(), s));
}
BENCHMARK(AllPairDistances)->Unit(benchmark::kMicrosecond);

// A probe lowered onto the marker in one request (stops at contact).
void LimitProbeMotion(benchmark::State& state) {
  const CollisionWorld& w = world();
  const KinematicTree& k = w.kinematics();
  const Configuration from = k.with(k.home(), {{"left.b", -3}, {"left.c", 5}, {"right.b", -3}});
  const Configuration to = k.with(from, {{"left.b", 20}});
  int queries = 0;
  for (auto _ : state) queries = limit_motion(w, from, to).distance_queries;
  state.counters["distance_queries"] = queries;
}
BENCHMARK(LimitProbeMotion)->Unit(benchmark::kMicrosecond);

// The stage tilted towards the column at short working distance (stops at the detector).
void LimitStageMotion(benchmark::State& state) {
  const CollisionWorld& w = world();
  const KinematicTree& k = w.kinematics();
  const Configuration from = k.with(k.home(), {{"stage.z", 8}, {"left.b", -3}, {"right.b", -3}});
  const Configuration to = k.with(from, {{"stage.z", 3}, {"stage.tilt", 40}});
  int queries = 0;
  for (auto _ : state) queries = limit_motion(w, from, to).distance_queries;
  state.counters["distance_queries"] = queries;
}
BENCHMARK(LimitStageMotion)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace semtwin

BENCHMARK_MAIN();
