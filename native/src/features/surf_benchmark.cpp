// Speed of SURF against OpenCV's cv::SIFT on the same images, in the same run, single-threaded,
// and of matching 3000 x 3000 descriptors. Prints the SIFT / SURF time ratios at the end.
//   build/native/src/features/surf_benchmark [--benchmark_repetitions=5]
#include <benchmark/benchmark.h>

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <cstdio>
#include <map>
#include <string>

#include "features/evaluation.hpp"

namespace semtwin {
namespace {

const GrayImage& graf() {
  static const GrayImage image = read_gray_image(SEMTWIN_TEST_DATA_DIR "/oxford/graf/img1.png");
  return image;
}

// A marker render (tests/data/README.md): the IR camera's 604 x 576 view of the home configuration.
const GrayImage& marker_render() {
  static const GrayImage image = read_gray_image(SEMTWIN_TEST_DATA_DIR "/marker_render_604x576.png");
  return image;
}

// A 604 x 576 crop of boat img1: the render's size, but a textured scene (about 3400 features).
const GrayImage& boat_crop() {
  static const GrayImage image = [] {
    GrayImage boat = read_gray_image(SEMTWIN_TEST_DATA_DIR "/oxford/boat/img1.png");
    GrayImage crop(604, 576);
    for (int y = 0; y < 576; ++y)
      for (int x = 0; x < 604; ++x) crop.at(x, y) = boat.at(x + 123, y + 52);
    return crop;
  }();
  return image;
}

// threshold and layers: 0 for the defaults.
void surf(benchmark::State& state, const GrayImage& image, int threads, double threshold = 0, int layers = 0) {
  SurfOptions options;
  options.threads = threads;
  if (threshold > 0) options.hessian_threshold = threshold;
  if (layers > 0) options.layers = layers;
  std::size_t n = 0;
  for (auto _ : state) {
    SurfFeatures f = detect_and_describe(image, options);
    n = f.features.size();
    benchmark::DoNotOptimize(f.descriptors.data());
  }
  state.counters["features"] = static_cast<double>(n);
}

void sift(benchmark::State& state, const GrayImage& image) {
  cv::setNumThreads(1);
  cv::Mat mat = to_mat(image);
  cv::Ptr<cv::SIFT> detector = cv::SIFT::create();
  std::size_t n = 0;
  for (auto _ : state) {
    std::vector<cv::KeyPoint> keypoints;
    cv::Mat descriptors;
    detector->detectAndCompute(mat, cv::noArray(), keypoints, descriptors);
    n = keypoints.size();
    benchmark::DoNotOptimize(descriptors.data);
  }
  state.counters["features"] = static_cast<double>(n);
}

// Real descriptors: graf img1 against img2 at a threshold low enough for 3000 each.
const std::pair<SurfFeatures, SurfFeatures>& sets3000() {
  static const std::pair<SurfFeatures, SurfFeatures> sets = [] {
    SurfOptions o;
    o.layers = 4;
    o.hessian_threshold = 8;  // Bay's 4 layers, about 5300 features (as before); the 3000 strongest are kept
    SurfFeatures a = detect_and_describe(graf(), o);
    SurfFeatures b = detect_and_describe(
        read_gray_image(SEMTWIN_TEST_DATA_DIR "/oxford/graf/img2.png"), o);
    a.features.resize(3000);
    a.descriptors.conservativeResize(3000, Eigen::NoChange);
    b.features.resize(3000);
    b.descriptors.conservativeResize(3000, Eigen::NoChange);
    return std::make_pair(a, b);
  }();
  return sets;
}

void match3000(benchmark::State& state, int threads) {
  const auto& sets = sets3000();
  MatchOptions o;
  o.threads = threads;
  std::size_t n = 0;
  for (auto _ : state) {
    std::vector<Match> m = match_descriptors(sets.first, sets.second, o);
    n = m.size();
    benchmark::DoNotOptimize(m.data());
  }
  state.counters["matches"] = static_cast<double>(n);
}

// The alternatives an index would be: OpenCV's brute force and its FLANN k-d trees (approximate),
// both asked for the two nearest neighbours of every descriptor in one direction only.
void opencv_match3000(benchmark::State& state, bool flann) {
  cv::setNumThreads(1);
  const auto& sets = sets3000();
  cv::Mat a(3000, 64, CV_32F), b(3000, 64, CV_32F);
  std::copy(sets.first.descriptors.data(), sets.first.descriptors.data() + 3000 * 64, a.ptr<float>());
  std::copy(sets.second.descriptors.data(), sets.second.descriptors.data() + 3000 * 64, b.ptr<float>());
  cv::Ptr<cv::DescriptorMatcher> matcher =
      flann ? cv::Ptr<cv::DescriptorMatcher>(cv::FlannBasedMatcher::create())
            : cv::Ptr<cv::DescriptorMatcher>(cv::BFMatcher::create(cv::NORM_L2));
  for (auto _ : state) {
    std::vector<std::vector<cv::DMatch>> knn;
    matcher->knnMatch(a, b, knn, 2);  // FLANN builds its trees inside: counted, as it must be per frame
    benchmark::DoNotOptimize(knn.data());
  }
}

BENCHMARK_CAPTURE(surf, graf_800x640, graf(), 1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(sift, graf_800x640, graf())->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(surf, marker_render_604x576, marker_render(), 1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(sift, marker_render_604x576, marker_render())->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(surf, boat_crop_604x576, boat_crop(), 1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(sift, boat_crop_604x576, boat_crop())->Unit(benchmark::kMillisecond);
// The OpenCV SURF figure was for about 3000 features on graf img1: the same count here
// (2995 at threshold 72 with the default 6 layers).
BENCHMARK_CAPTURE(surf, graf_800x640_3000features, graf(), 1, 72.0)->Unit(benchmark::kMillisecond);
// Bay's 4 layers at threshold 16 (the default before layers=6): what the denser scales cost.
BENCHMARK_CAPTURE(surf, graf_800x640_4layers, graf(), 1, 16.0, 4)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(surf, graf_800x640_2threads, graf(), 2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(match3000, 1thread, 1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(match3000, 2threads, 2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(opencv_match3000, bruteforce_one_way, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(opencv_match3000, flann_kdtree_one_way, true)->Unit(benchmark::kMillisecond);

// Console output as usual, and the times kept for the ratios.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  std::map<std::string, double> ms, cpu_ms;
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    // With repetitions, the median; otherwise the single run. Times are in the unit asked, ms.
    for (const Run& run : runs) {
      if (run.run_type == Run::RT_Aggregate && run.aggregate_name != "median") continue;
      std::string name = run.run_name.function_name;
      if (!run.run_name.args.empty()) name += "/" + run.run_name.args;
      ms[name] = run.GetAdjustedRealTime();
      cpu_ms[name] = run.GetAdjustedCPUTime();
    }
  }
};

}  // namespace
}  // namespace semtwin

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  semtwin::RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  // Wall-clock and CPU time: on a shared machine the CPU-time ratio is the steadier of the two.
  for (const char* image : {"graf_800x640", "graf_800x640_3000features", "graf_800x640_4layers",
                            "marker_render_604x576", "boat_crop_604x576"}) {
    const std::string surf = std::string("surf/") + image;
    const std::string sift = std::string("sift/") + (std::string(image).rfind("graf", 0) == 0 ? "graf_800x640" : image);
    if (!reporter.ms.count(surf) || !reporter.ms.count(sift)) continue;
    std::printf("%-26s SURF %6.1f ms (cpu %6.1f)   SIFT %6.1f ms (cpu %6.1f)   SIFT/SURF = %.2f (cpu %.2f)\n", image,
                reporter.ms[surf], reporter.cpu_ms[surf], reporter.ms[sift], reporter.cpu_ms[sift],
                reporter.ms[sift] / reporter.ms[surf], reporter.cpu_ms[sift] / reporter.cpu_ms[surf]);
  }
  std::printf("(issue's reference, single-threaded: OpenCV contrib SURF 327 ms / SIFT 120 ms on graf img1, "
              "61 ms / 25 ms on a 604x576 marker render; 10x that SURF means SIFT/SURF >= 3.7)\n");
  benchmark::Shutdown();
  return 0;
}
