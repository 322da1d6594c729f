// Hand-eye on ViSP's real eye-in-hand data (tests/data/visp-handeye/eye-in-hand: a Franka Panda
// carrying a camera over a 9x6 chessboard, the robot's poses from its kinematics), against ViSP's
// published result for the same files; and the station's own case (camera fixed, target on the
// carrier) closed on synthetic views, with the refusals of bad sets of views.
#include "calibration/hand_eye.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <opencv2/calib3d.hpp>
#include <fstream>
#include <functional>
#include <random>
#include <regex>
#include <sstream>

#include "calibration/pose_conversions.hpp"
#include "calibration/tag_views.hpp"
#include "calibration/test_support.hpp"
#include "core/error.hpp"

namespace semtwin::calibration {
namespace {

using test::message_of;

const std::string kDir = std::string(SEMTWIN_TEST_DATA_DIR) + "/visp-handeye/eye-in-hand/";
const std::string kToHandDir = std::string(SEMTWIN_TEST_DATA_DIR) + "/visp-handeye/eye-to-hand/";
constexpr double kDeg = 180.0 / M_PI;

std::string text_of(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

// ViSP's vpPoseVector YAML: [tx ty tz (m), theta-u (rad)], here in mm.
Eigen::Isometry3d read_pose_vector(const std::string& path) {
  const std::string t = text_of(path);
  std::vector<double> v;
  const std::regex number(R"(\[\s*([-+0-9.eE]+)\s*\])");
  for (auto it = std::sregex_iterator(t.begin(), t.end(), number); it != std::sregex_iterator(); ++it)
    v.push_back(std::stod((*it)[1]));
  EXPECT_EQ(v.size(), 6u) << path;
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.translation() = 1000.0 * Eigen::Vector3d(v[0], v[1], v[2]);
  p.linear() = rotation_from_vector({v[3], v[4], v[5]});
  return p;
}

double xml_value(const std::string& text, const std::string& tag) {
  std::smatch m;
  EXPECT_TRUE(std::regex_search(text, m, std::regex("<" + tag + ">([-+0-9.eE]+)</" + tag + ">"))) << tag;
  return std::stod(m[1]);
}

geometry::Camera franka_camera() {
  const std::string xml = text_of(kDir + "franka_camera.xml");
  Eigen::Matrix3d K;
  K << xml_value(xml, "px"), 0, xml_value(xml, "u0"), 0, xml_value(xml, "py"), xml_value(xml, "v0"), 0, 0, 1;
  return geometry::Camera::from_matrix(K);
}

const Board kVispBoard{9, 6, 23.6};

std::vector<HandEyeView> visp_views() {
  std::vector<HandEyeView> views;
  for (int i = 1; i <= 8; ++i) {
    const std::string n = std::to_string(i);
    views.push_back({detect_board_in_file(kDir + "franka_image-" + n + ".png", kVispBoard),
                     read_pose_vector(kDir + "franka_pose_rPe_" + n + ".yaml")});
  }
  return views;
}

// The RMS reprojection error of every corner through the chain camera_from_target_i =
// (base_from_hand_i * hand_from_camera)^-1 * base_from_target, by OpenCV's projectPoints.
double chain_rms_px(const std::vector<HandEyeView>& views, const Board& board, const geometry::Camera& cam,
                    const Eigen::Isometry3d& hand_from_camera, const Eigen::Isometry3d& base_from_target) {
  cv::Mat K = (cv::Mat_<double>(3, 3) << cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1);
  double sum = 0;
  std::size_t n = 0;
  for (const auto& v : views) {
    cv::Mat r, t;
    cv_from_isometry((v.base_from_hand * hand_from_camera).inverse() * base_from_target, r, t);
    std::vector<cv::Point2f> p;
    cv::projectPoints(board.corners_mm(), r, t, K, cv::Mat(), p);
    for (std::size_t i = 0; i < p.size(); ++i) sum += std::pow(cv::norm(p[i] - v.board.corners_px[i]), 2), ++n;
  }
  return std::sqrt(sum / static_cast<double>(n));
}

double angle_between_deg(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return Eigen::AngleAxisd(Eigen::Matrix3d(a.linear().transpose() * b.linear())).angle() * kDeg;
}

TEST(HandEye, ViSPEyeInHandDataAgainstViSPsPublishedResult) {
  const auto views = visp_views();
  const geometry::Camera cam = franka_camera();
  const HandEye h = calibrate_hand_eye(views, kVispBoard, cam, Mounting::camera_on_hand);
  ASSERT_EQ(h.views_used.size(), 8u);
  // ViSP's tutorial: eMc t = (57.7152, -33.92489, -42.2769) mm, theta-u (0.00178353 0.00917375 1.58178236);
  // rMo t = (536.48585, 123.94574, 91.55743) mm, theta-u (2.22636085 -2.21391655 0.02071767).
  Eigen::Isometry3d eMc = Eigen::Isometry3d::Identity(), rMo = Eigen::Isometry3d::Identity();
  eMc.translation() << 57.71520, -33.92489, -42.27690;
  eMc.linear() = rotation_from_vector({0.00178353, 0.00917375, 1.58178236});
  rMo.translation() << 536.48585, 123.94574, 91.55743;
  rMo.linear() = rotation_from_vector({2.22636085, -2.21391655, 0.02071767});
  const double start_dt = (h.start_mount_from_camera.translation() - eMc.translation()).norm();
  const double start_dr = angle_between_deg(eMc, h.start_mount_from_camera);
  const double dt = (h.mount_from_camera.translation() - eMc.translation()).norm();
  const double dr = angle_between_deg(eMc, h.mount_from_camera);
  const double visp_rms = chain_rms_px(views, kVispBoard, cam, eMc, rMo);
  double mean_t = 0, mean_r = 0;
  for (std::size_t v = 0; v < 8; ++v) mean_t += h.view_translation_mm[v] / 8, mean_r += h.view_rotation_deg[v] / 8;
  std::printf("eye-in-hand against ViSP: start (%s) %.2f mm %.3f deg; refined %.2f mm %.3f deg, rms %.3f px "
              "(ViSP's solution %.3f px); per-view %.2f mm %.3f deg (ViSP: 5.4 mm, 0.46 deg)\n",
              h.start_method.c_str(), start_dt, start_dr, dt, dr, h.rms_px, visp_rms, mean_t, mean_r);
  // The closed-form start solves what ViSP's solver solves (the motions' AX = XB): the same answer.
  EXPECT_LT(start_dt, 1.0);
  EXPECT_LT(start_dr, 0.1);
  // The refinement minimises the corners' reprojection, where the robot's own pose errors (ViSP's
  // 5.4 mm and 0.46 deg per view) pull the answer away: it must fit the images better than
  // ViSP's solution does, and stay within those per-view errors' reach of it.
  EXPECT_LT(h.rms_px, visp_rms);
  EXPECT_LT(dt, 10.0);
  EXPECT_LT(dr, 5.0);
}

// The station's own case on real images: ViSP's eye-to-hand set, a fixed camera watching a 48 mm
// AprilTag (36h11; its SOURCE.txt says id 0, OpenCV decodes it as id 10 in all eight images, so the
// one tag in view is taken) on the robot's hand, as the IR camera watches the marker on the stage.
TEST(HandEye, ViSPEyeToHandDataAgainstViSPsPublishedResult) {
  std::vector<HandEyeView> views;
  for (int i = 1; i <= 8; ++i) {
    const std::string n = std::to_string(i);
    views.push_back({detect_apriltag_in_file(kToHandDir + "franka_image-" + n + ".png", -1),
                     read_pose_vector(kToHandDir + "franka_pose_rPe_" + n + ".yaml")});
  }
  const HandEye h = calibrate_hand_eye(views, tag_corners_mm(48.0), franka_camera(), Mounting::camera_fixed);
  ASSERT_EQ(h.views_used.size(), 8u);
  // ViSP's tutorial: rMc t = (954.0358, -51.23574, 476.2201) mm, eMo t = (22.03508, -5.13830, -55.63139) mm
  // (the tag's frame at its centre in both; its axes' convention may differ, its origin does not).
  const Eigen::Vector3d rMc(954.0358, -51.23574, 476.2201), eMo(22.03508, -5.13830, -55.63139);
  const double d_camera = (h.mount_from_camera.translation() - rMc).norm();
  const double d_tag = (h.carrier_from_target.translation() - eMo).norm();
  double mean_t = 0, mean_r = 0;
  for (std::size_t v = 0; v < 8; ++v) mean_t += h.view_translation_mm[v] / 8, mean_r += h.view_rotation_deg[v] / 8;
  std::printf("eye-to-hand against ViSP: start (%s) %.2f mm; camera %.2f mm, tag %.2f mm; rms %.3f px; sigma t "
              "(%.2f %.2f %.2f) mm; per-view %.2f mm %.3f deg (ViSP: 2.4 mm, 0.51 deg)\n",
              h.start_method.c_str(), (h.start_mount_from_camera.translation() - rMc).norm(), d_camera, d_tag, h.rms_px, h.sigma_camera.translation_mm.x(), h.sigma_camera.translation_mm.y(),
              h.sigma_camera.translation_mm.z(), mean_t, mean_r);
  // The closed-form start solves ViSP's problem (AX = XB on the motions): the same camera position.
  EXPECT_LT((h.start_mount_from_camera.translation() - rMc).norm(), 1.0);
  // The refinement fits the corners instead, pulled by the robot's pose errors (ViSP: 2.4 mm and
  // 0.51 deg per view, mean); the camera is a metre away, so a tenth of a degree there is 2 mm
  // here. The per-view rotation is the weak part of four corners' PnP, not a figure to hold.
  EXPECT_LT(d_camera, 10.0);
  EXPECT_LT(d_tag, 5.0);
  EXPECT_LT(mean_t, 2 * 2.4);
  EXPECT_LT(h.rms_px, 10.0);
}

// The station: camera fixed in the chamber, the target carried by a stage that shifts and turns.
struct StationScene {
  geometry::Camera camera = [] {
    Eigen::Matrix3d K;
    K << 1024.1, 0, 301.5, 0, 1023.5, 287.5, 0, 0, 1;
    return geometry::Camera::from_matrix(K, geometry::Distortion{-0.12, 0.05, 4e-4, -3e-4, 0});
  }();
  Board board{9, 6, 1.0};
  Eigen::Isometry3d base_from_camera, hand_from_target;
  StationScene() {
    base_from_camera = Eigen::Isometry3d::Identity();
    base_from_camera.linear() = rotation_from_vector({1.9, -0.4, 0.3});
    base_from_camera.translation() << -65, -60, 35;
    hand_from_target = Eigen::Isometry3d::Identity();
    hand_from_target.linear() = rotation_from_vector({0, 0, 0.2});
    hand_from_target.translation() << -4, -2.5, 1;
  }
  // The target's corners where the camera sees it with the hand at base_from_hand, with noise.
  HandEyeView view(const Eigen::Isometry3d& base_from_hand, std::mt19937& rng, double noise_px) const {
    std::normal_distribution<double> n(0, noise_px);
    HandEyeView v{{"view", {604, 576}, true, {}}, base_from_hand};
    const Eigen::Isometry3d c = base_from_camera.inverse() * base_from_hand * hand_from_target;
    for (const auto& p : board.corners_mm()) {
      const Eigen::Vector3d x = c * Eigen::Vector3d(p.x, p.y, p.z);
      const Eigen::Vector2d px = camera.pixel(camera.distort({x.x() / x.z(), x.y() / x.z()}));
      v.board.corners_px.emplace_back(float(px.x() + n(rng)), float(px.y() + n(rng)));
    }
    return v;
  }
  // A stage pose aiming the marker about where the camera looks (101 mm ahead of it).
  Eigen::Isometry3d stage(double rz_deg, double tilt_deg, const Eigen::Vector3d& shift) const {
    Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
    p.linear() = (Eigen::AngleAxisd(tilt_deg / kDeg, Eigen::Vector3d::UnitX()) *
                  Eigen::AngleAxisd(rz_deg / kDeg, Eigen::Vector3d::UnitZ())).toRotationMatrix();
    p.translation() = shift;
    return p;
  }
};

TEST(HandEye, FixedCameraRecoversTheStationsPoseWithinItsSigma) {
  StationScene s;
  std::mt19937 rng(3);
  // Turned so that the target faces the camera: found by the look-at of the camera's axis.
  const Eigen::Vector3d ahead = s.base_from_camera * Eigen::Vector3d(0, 0, 101);
  std::vector<HandEyeView> views;
  for (double rz : {-20.0, 0.0, 25.0})
    for (double tilt : {0.0, 15.0, 30.0}) {
      Eigen::Isometry3d base_from_hand = s.stage(rz, tilt, Eigen::Vector3d::Zero());
      base_from_hand.translation() = ahead - base_from_hand.linear() * s.hand_from_target.translation();
      views.push_back(s.view(base_from_hand, rng, 0.05));
    }
  const HandEye h = calibrate_hand_eye(views, s.board, s.camera, Mounting::camera_fixed);
  const Eigen::Vector3d dt = h.mount_from_camera.translation() - s.base_from_camera.translation();
  const double dr =
      Eigen::AngleAxisd(Eigen::Matrix3d(s.base_from_camera.linear().transpose() * h.mount_from_camera.linear())).angle() *
      kDeg;
  for (int i = 0; i < 3; ++i) EXPECT_LT(std::abs(dt(i)), 4 * h.sigma_camera.translation_mm(i) + 1e-6) << i;
  EXPECT_LT(dt.norm(), 0.1);
  EXPECT_LT(dr, 0.05);
  EXPECT_NEAR(h.rms_px, 0.05 * std::sqrt(2.0), 0.01);  // the noise put in (per axis; RMS is per point)
  EXPECT_GT(h.sigma_camera.translation_mm.norm(), 1e-4);
}

TEST(HandEye, RefinedWithTheIntrinsicsFromAWrongStart) {
  StationScene s;
  s.board = Board{9, 6, 2.5};  // a plate over much of the view, as scripts/check_calibration_closed.py
  std::mt19937 rng(9);
  const Eigen::Vector3d ahead = s.base_from_camera * Eigen::Vector3d(0, 0, 101);
  std::vector<HandEyeView> views;
  for (double rz : {-30.0, 0.0, 30.0})
    for (double tilt : {-5.0, 12.0, 28.0}) {
      Eigen::Isometry3d b = s.stage(rz, tilt, Eigen::Vector3d::Zero());
      b.translation() = ahead - b.linear() * s.hand_from_target.translation() + Eigen::Vector3d(rz / 20, tilt / 20, 0);
      views.push_back(s.view(b, rng, 0.05));
    }
  geometry::Camera start = s.camera;  // an intrinsics calibration's error: 0.5 % on f, 5 px on c
  start.fx *= 1.005, start.fy *= 0.995, start.cx += 5, start.cy -= 4, start.distortion.k1 += 0.03;
  HandEyeOptions o;
  o.refine_intrinsics = true;
  const HandEye h = calibrate_hand_eye(views, s.board, start, Mounting::camera_fixed, o);
  EXPECT_NEAR(h.camera.fx, s.camera.fx, 4 * h.sigma_K[0]);
  EXPECT_NEAR(h.camera.cx, s.camera.cx, 4 * h.sigma_K[2]);
  EXPECT_NEAR(h.camera.cy, s.camera.cy, 4 * h.sigma_K[3]);
  EXPECT_LT(std::abs(h.camera.fx / s.camera.fx - 1), 0.002);
  EXPECT_LT((h.mount_from_camera.translation() - s.base_from_camera.translation()).norm(), 0.1);
  EXPECT_NEAR(h.rms_px, 0.05 * std::sqrt(2.0), 0.01);
  // Without the refinement the wrong intrinsics stay and the pose takes their error.
  const HandEye fixed = calibrate_hand_eye(views, s.board, start, Mounting::camera_fixed);
  EXPECT_GT(fixed.rms_px, 2 * h.rms_px);
}

TEST(HandEye, TurnsAboutOneAxisOnlyAndTooFewViewsAreRefused) {
  StationScene s;
  std::mt19937 rng(5);
  const Eigen::Vector3d ahead = s.base_from_camera * Eigen::Vector3d(0, 0, 101);
  std::vector<HandEyeView> views;
  for (double rz : {-20.0, 0.0, 20.0, 40.0}) {
    Eigen::Isometry3d b = s.stage(rz, 20, Eigen::Vector3d::Zero());
    b.translation() = ahead - b.linear() * s.hand_from_target.translation();
    views.push_back(s.view(b, rng, 0.05));
  }
  std::string m = message_of([&] { calibrate_hand_eye(views, s.board, s.camera, Mounting::camera_fixed); });
  EXPECT_NE(m.find("views all alike (degenerate)"), std::string::npos) << m;
  EXPECT_NE(m.find("about one axis only"), std::string::npos) << m;
  EXPECT_NE(m.find("two different axes"), std::string::npos) << m;
  views.resize(2);
  m = message_of([&] { calibrate_hand_eye(views, s.board, s.camera, Mounting::camera_fixed); });
  EXPECT_NE(m.find("too few views: the target was found in 2 view(s), at least 3"), std::string::npos) << m;
}

}  // namespace
}  // namespace semtwin::calibration
