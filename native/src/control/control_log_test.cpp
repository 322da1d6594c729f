#include "control/control_log.hpp"

#include <gtest/gtest.h>
#include <sys/resource.h>

#include <algorithm>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "control/controller.hpp"
#include "control/coarse_camera_for_tests.hpp"
#include "control/simulated_camera.hpp"
#include "control/simulated_plant.hpp"
#include "core/error.hpp"
#include "core/scratch_dir.hpp"
#include "setup/setup.hpp"

namespace semtwin::control {
namespace {

std::string temp_path(const std::string& name) {
  return (scratch_dir("semtwin_control_log_test").concat("_" + name)).string();
}

std::string read_all(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// This process's files limited to `bytes` (RLIMIT_FSIZE: a write beyond fails with EFBIG, as on a
// full disk; SIGXFSZ ignored, so that it is a failed write and not a killed process) while it lives.
class FileSizeLimit {
 public:
  explicit FileSizeLimit(rlim_t bytes) {
    getrlimit(RLIMIT_FSIZE, &old_);
    old_handler_ = std::signal(SIGXFSZ, SIG_IGN);
    rlimit small = old_;
    small.rlim_cur = bytes;
    setrlimit(RLIMIT_FSIZE, &small);
  }
  ~FileSizeLimit() {
    setrlimit(RLIMIT_FSIZE, &old_);
    std::signal(SIGXFSZ, old_handler_);
  }

 private:
  rlimit old_{};
  void (*old_handler_)(int) = nullptr;
};

TEST(ControlLog, WritesItsHeaderAndEveryLineWhole) {
  const std::string path = temp_path("whole.log");
  {
    ControlLog log(path);
    log.write(0.5, "move", "stage.x", "12 steps");
    log.write(1.0, "stop", "", "done");
    EXPECT_EQ(log.file_error(), "");
    EXPECT_EQ(log.lines_written(), 2u);
  }
  const std::string text = read_all(path);
  EXPECT_EQ(text.rfind("wall_time\tclock_s\tkind\tjoint\tdetail\n", 0), 0u) << text;
  EXPECT_NE(text.find("\t0.500000\tmove\tstage.x\t12 steps\n"), std::string::npos) << text;
  EXPECT_NE(text.find("\t1.000000\tstop\t-\tdone\n"), std::string::npos) << text;
  std::filesystem::remove(path);
}

TEST(ControlLog, AFullDiskKeepsTheWholeLinesAndSaysHowMany) {
  const std::string path = temp_path("full.log");
  const std::string detail(40, 'd');
  std::size_t kept = 0;
  std::string error;
  {
    FileSizeLimit limit(1000);
    ControlLog log(path);
    for (int i = 0; i < 100 && log.file_error().empty(); ++i) log.write(i, "frame", "", detail);
    error = log.file_error();
    kept = log.lines_written();
    EXPECT_NE(log.tail(2).front().find("stopped after"), std::string::npos);  // the UI's tail says it
  }
  const std::string text = read_all(path);
  ASSERT_FALSE(text.empty());
  EXPECT_EQ(text.back(), '\n') << "the file ends inside a line";
  EXPECT_LE(text.size(), 1000u);
  const auto lines = static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
  EXPECT_NE(error.find("stopped after " + std::to_string(lines - 1) + " lines"), std::string::npos) << error;
  EXPECT_NE(error.find(path), std::string::npos) << error;
  EXPECT_NE(error.find("those lines are kept"), std::string::npos) << error;
  EXPECT_GT(kept, lines - 1);  // the lines after the failure are in memory only
  std::filesystem::remove(path);
}

TEST(ControlLog, AnUnwritablePathIsRefusedWithWhy) {
  try {
    ControlLog log("/proc/semtwin_no_such_dir/control.log");
    FAIL() << "accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot write '/proc/semtwin_no_such_dir/control.log'"), std::string::npos)
        << e.what();
  }
  try {
    ControlLog log("/dev/full");  // the header cannot be written
    FAIL() << "accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("No space left on device"), std::string::npos) << e.what();
  }
}

TEST(ControlLog, AStationThatCannotKeepItsLogRefusesToMove) {
  const semtwin::Setup setup = load_setup(std::string(SEMTWIN_SOURCE_DIR) + "/scenes/hitachi_s4500_motorised.json");
  const KinematicTree tree(setup);
  SimulatedPlant plant(setup, tree.home());
  const SimulatedCameraOptions camera_options = coarse_camera_for_tests();
  SimulatedCamera camera(setup, plant, camera_options);
  ControlOptions o;
  o.log_path = temp_path("station.log");
  o.measurement.register_frames = 2;
  o.measurement.renderer.pixel_samples = 2;
  o.measurement.renderer.bounce_samples = 1;
  FileSizeLimit limit(300);  // the header and the first lines of the start
  Controller c(setup, plant, camera, tree.home(), o);
  ASSERT_NE(c.log().file_error(), "");
  Configuration target = tree.home();
  target[tree.joint_index("stage.x")] += 0.5;
  const Configuration before = plant.truth();
  const ControlResult r = c.go_to(target);
  EXPECT_EQ(r.status, ControlStatus::refused);
  EXPECT_NE(r.reason.find("no move without the log"), std::string::npos) << r.reason;
  EXPECT_EQ(r.steps, 0);
  EXPECT_TRUE(plant.truth().isApprox(before));
  std::filesystem::remove(o.log_path);
}

}  // namespace
}  // namespace semtwin::control
