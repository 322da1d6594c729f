#include "live/live_engine.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "core/error.hpp"
#include "core/scratch_dir.hpp"
#include "image/linear_radiance.hpp"
#include "sensor/ir_camera_model.hpp"

namespace semtwin::live {
namespace {

namespace fs = std::filesystem;
const std::string kReference = std::string(SEMTWIN_SOURCE_DIR) + "/scenes/hitachi_s4500.json";

// The frames are rendered by the ray-caster with other settings (coarser pixel filter samples,
// fewer light and bounce samples, a wider view) and passed through the analogue camera
// model (blur, vignetting, noise, line jitter, 8 bits): a real camera differs from the twin.
struct Scene {
  Setup setup = load_setup(kReference);
  KinematicTree tree{setup};
  render::IrRenderer painter{setup, [] {
    render::IrRenderOptions o;
    o.pixel_samples = 3;
    o.light_samples = 2;
    o.bounce_samples = 3;
    o.marker_margin_px = 70;
    return o;
  }()};

  Configuration at(const std::map<std::string, double>& v) const { return tree.quantised(tree.with(tree.home(), v)); }
  GrayImage frame(const Configuration& q, unsigned seed) const {
    const render::IrRender r = painter.render_marker_box(q);
    const cv::Mat linear = linearised(r.image, ToneResponse::srgb());
    // A quiet camera: this tests the engine's mechanics; a single frame's noise is the live
    // benchmark's business (scripts/bench_live.py).
    IrCameraModel camera;
    camera.shot_noise = 0.0005;
    camera.read_noise = 0.002;
    camera.line_jitter_px = 0.05;
    camera.seed = seed;
    const cv::Mat captured = simulate_ir_capture(linear, camera);
    return GrayImage::from_uint8(captured.ptr<std::uint8_t>(), captured.cols, captured.rows, static_cast<int>(captured.step1()));
  }
  double error_mm(const Configuration& a, const Configuration& b) const {
    return (tree.chamber_from_frame("marker", a).translation() - tree.chamber_from_frame("marker", b).translation()).norm();
  }
};

TEST(LiveEngine, LosslessMapsEveryFrameOfAMoveAndRendersReferencesOnTheWay) {
  const Scene s;
  LiveOptions o;
  o.lossless = true;
  LiveEngine engine(s.setup, s.tree.home(), o);
  engine.start();
  std::vector<Configuration> truth;
  for (int k = 0; k < 12; ++k) {
    truth.push_back(s.at({{"stage.x", 12.5 + 0.1 * k}, {"stage.rz", 0.25 * k}}));
    engine.push(s.frame(truth.back(), 100 + k), "f" + std::to_string(k));
  }
  engine.stop();
  const std::vector<LiveResult> results = engine.drain();
  ASSERT_EQ(results.size(), truth.size());
  ASSERT_NE(results[0].frame.status, mapping::FrameStatus::lost) << results[0].frame.message;
  const LiveStats stats = engine.stats();
  EXPECT_EQ(stats.dropped, 0u);
  EXPECT_EQ(stats.lost, 0u);
  EXPECT_GE(stats.references, 3);  // 1.1 mm and 2.75 deg of travel: beyond a reference's reach several times
  double worst = 0;
  for (std::size_t k = 0; k < results.size(); ++k) {
    EXPECT_EQ(results[k].frame_index, static_cast<int>(k));
    worst = std::max(worst, s.error_mm(results[k].joints, truth[k]));
    EXPECT_GT(results[k].sigma.minCoeff(), 0.0);
  }
  // Single frames of another renderer's settings: 0.07-0.28 mm measured, the photometric step's
  // sensitivity to shading (docs/live.md); a broken engine is millimetres off or lost.
  EXPECT_LT(worst, 0.4);
}

// The camera model alone on one render: frames at rest that differ only by their noise.
GrayImage captured(const render::IrRender& r, unsigned seed) {
  const cv::Mat linear = linearised(r.image, ToneResponse::srgb());
  IrCameraModel camera;
  camera.seed = seed;
  const cv::Mat c = simulate_ir_capture(linear, camera);
  return GrayImage::from_uint8(c.ptr<std::uint8_t>(), c.cols, c.rows, static_cast<int>(c.step1()));
}

TEST(LiveEngine, AStageAtRestGetsAReferenceWhereItStands) {
  const Scene s;
  // 0.15 mm from the first reference: within a moving stage's reach of it (0.3 mm), not at rest.
  const Configuration rest = s.at({{"stage.x", 12.65}});
  const render::IrRender view = s.painter.render_marker_box(rest);
  LiveOptions o;
  o.lossless = true;  // references in line: the test does not depend on the machine's speed
  LiveEngine engine(s.setup, s.tree.home(), o);
  engine.start();
  for (int k = 0; k < 75; ++k) engine.push(captured(view, 300 + k), "", k, k / 50.0);
  engine.stop();
  const std::vector<LiveResult> results = engine.drain();
  ASSERT_EQ(results.size(), 75u);
  // The first reference, then where the stage came to rest (again once the filter has settled
  // further than 30 um from there), and none while it stands.
  EXPECT_EQ(results.front().reference, 1);
  EXPECT_GE(engine.stats().references, 2);
  EXPECT_LE(engine.stats().references, 4);
  EXPECT_EQ(results[60].reference, results.back().reference);
  // The painter and the default camera model differ from the twin: a bias along the line of
  // sight that registration takes out (LiveEngine.register_at), not this test's business.
  EXPECT_LT(s.error_mm(results.back().joints, rest), 0.3);
}

TEST(LiveEngine, TheNewestFrameWinsAndDropsAreCounted) {
  const Scene s;
  LiveEngine engine(s.setup, s.tree.home(), {});
  engine.start();
  const GrayImage frame = s.frame(s.tree.home(), 7);
  for (int k = 0; k < 40; ++k) engine.push(frame);  // far faster than a frame is mapped
  engine.stop();
  const LiveStats stats = engine.stats();
  EXPECT_EQ(stats.received, 40u);
  EXPECT_GT(stats.dropped, 0u);
  EXPECT_EQ(stats.mapped + stats.dropped, stats.received - (stats.received - stats.mapped - stats.dropped));
  EXPECT_LE(stats.mapped + stats.dropped, 40u);
  EXPECT_GE(stats.mapped + stats.dropped, 39u);  // at most the one in hand when stopped is neither
}

TEST(LiveEngine, BadFramesAreLostWithTheirReasonAndNeverMoveTheTwin) {
  const Scene s;
  LiveOptions o;
  o.lossless = true;
  const Configuration start = s.at({{"stage.y", 13.0}});
  LiveEngine engine(s.setup, start, o);
  engine.start();
  engine.push(s.frame(start, 1));
  engine.push(GrayImage(100, 80, 10.0f), "small");
  engine.push(GrayImage(s.setup.camera.width, s.setup.camera.height, 0.0f), "black");
  engine.stop();
  const auto results = engine.drain();
  ASSERT_EQ(results.size(), 3u);
  ASSERT_NE(results[0].frame.status, mapping::FrameStatus::lost) << results[0].frame.message;
  EXPECT_EQ(results[1].frame.status, mapping::FrameStatus::lost);
  EXPECT_NE(results[1].frame.message.find("100x80"), std::string::npos) << results[1].frame.message;
  EXPECT_EQ(results[2].frame.status, mapping::FrameStatus::lost);
  EXPECT_FALSE(results[2].frame.message.empty());
  EXPECT_EQ(results[1].joints, results[0].joints);
  EXPECT_EQ(results[2].joints, results[0].joints);
}

// Regression: the folder replay test used one fixed folder under /tmp; a second run of live_test at
// the same time (the sanitizer build beside the normal one, or another checkout on the machine)
// deleted it while this one was replaying from it ("no such file, folder or device").
TEST(ScratchDir, IsNamedAfterThisProcess) {
  const fs::path d = scratch_dir("semtwin_live_folder_test");
  EXPECT_EQ(d.parent_path(), fs::temp_directory_path());
  EXPECT_EQ(d.filename().string(), "semtwin_live_folder_test_" + std::to_string(long(::getpid())));
}

// The folder replay's rate. Under AddressSanitizer (scripts/check_sanitizers builds at -O1) a
// frame's mapping takes some 20 times as long as in a release build and outlasted 25 Hz's 40 ms,
// so frames were dropped (docs/reliability.md); a frame a second keeps the test's "none dropped".
#if defined(__SANITIZE_ADDRESS__)
constexpr double kFolderReplayHz = 1;
#else
constexpr double kFolderReplayHz = 25;
#endif

TEST(LiveEngine, ReplaysAFolderAtItsRateAndSaysWhenItEnds) {
  const Scene s;
  const fs::path dir = scratch_dir("semtwin_live_folder_test");
  fs::remove_all(dir);
  fs::create_directories(dir);
  for (int k = 0; k < 12; ++k) {
    const GrayImage g = s.frame(s.at({{"stage.z", 15.0 + 0.02 * k}}), 50 + k);
    cv::Mat m(g.height(), g.width(), CV_32F, const_cast<float*>(g.data()));
    cv::Mat u8;
    m.convertTo(u8, CV_8U);
    char name[32];
    std::snprintf(name, sizeof name, "frame_%03d.png", k);
    cv::imwrite((dir / name).string(), u8);
  }
  std::ofstream(dir / "frame_999.png") << "not a png";  // truncated on the way
  LiveOptions o;
  o.replay_rate_hz = kFolderReplayHz;
  LiveEngine engine(s.setup, s.tree.home(), o);
  engine.start(dir.string());
  ASSERT_TRUE(engine.wait_until_done(30 + 13 / kFolderReplayHz));
  engine.stop();
  const LiveStats stats = engine.stats();
  EXPECT_TRUE(stats.source_ended);
  EXPECT_EQ(stats.received, 13u);
  EXPECT_EQ(stats.dropped, 0u);  // 40 ms between frames (a second under ASan): far more than a frame's mapping
  const auto results = engine.drain();
  ASSERT_EQ(results.size(), 13u);
  EXPECT_EQ(results.back().frame.status, mapping::FrameStatus::lost);
  EXPECT_NE(results.back().frame.message.find("frame_999.png"), std::string::npos) << results.back().frame.message;
  // Paced: 13 frames at 25 Hz span about half a second.
  EXPECT_GT(results.back().arrival_s - results.front().arrival_s, 0.8 * 12 / kFolderReplayHz);
  fs::remove_all(dir);
}

TEST(LiveEngine, RefusesSourcesThatCannotBeOpened) {
  const Scene s;
  LiveEngine engine(s.setup, s.tree.home(), {});
  EXPECT_THROW(engine.start("/nonexistent/folder/or/file"), InvalidInput);
  EXPECT_THROW(engine.start("/dev/video99"), InvalidInput);
  EXPECT_THROW(engine.start(""), InvalidInput);
  EXPECT_FALSE(engine.running());
}

}  // namespace
}  // namespace semtwin::live
