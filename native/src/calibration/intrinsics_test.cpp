// Intrinsics on OpenCV's own sample chessboards (left01-14.jpg, Debian's opencv-doc, copied into
// tests/data/opencv-chessboards): against the left_intrinsics.yml OpenCV ships for them and ViSP's
// published calibration of the same images; the bad inputs are refused with a message saying what.
#include "calibration/intrinsics.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <functional>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "calibration/test_support.hpp"
#include "core/error.hpp"

namespace semtwin::calibration {
namespace {

using test::message_of;

const std::string kDir = std::string(SEMTWIN_TEST_DATA_DIR) + "/opencv-chessboards/";
const Board kBoard{9, 6, 25.0};

std::vector<std::string> left_images() {
  std::vector<std::string> out;
  for (int i : {1, 2, 3, 4, 5, 6, 7, 8, 9, 11, 12, 13, 14}) {
    char name[32];
    std::snprintf(name, sizeof name, "left%02d.jpg", i);
    out.push_back(kDir + name);
  }
  return out;
}

std::vector<BoardView> detect_all(const std::vector<std::string>& paths, const Board& board = kBoard, int window = 0) {
  std::vector<BoardView> views;
  for (const auto& p : paths) views.push_back(detect_board_in_file(p, board, window));
  return views;
}

// Detection is the slow part (some 0.05 s an image): once for the whole suite. The published
// figures were made with OpenCV's sample's corner window (half-size 11): compared like for like.
const std::vector<BoardView>& left_views() {
  static const std::vector<BoardView> views = detect_all(left_images(), kBoard, 11);
  return views;
}

TEST(Intrinsics, LeftImagesMatchViSPAndOpenCVPublishedFigures) {
  const Intrinsics c = calibrate_intrinsics(left_views(), kBoard);
  ASSERT_EQ(c.views_used.size(), 13u);
  EXPECT_TRUE(c.views_without_board.empty());
  // ViSP's tutorial on the same images: px 537.0, py 537.4, u0 344.1, v0 235.2, 0.434 px.
  EXPECT_NEAR(c.K(0, 0), 537.0, 0.01 * 537.0);
  EXPECT_NEAR(c.K(1, 1), 537.4, 0.01 * 537.4);
  EXPECT_NEAR(c.K(0, 2), 344.1, 0.01 * 344.1);
  EXPECT_NEAR(c.K(1, 2), 235.2, 0.01 * 235.2);
  EXPECT_NEAR(c.rms_px, 0.434, 0.05);
  // OpenCV's left_intrinsics.yml (fixed aspect ratio): f 535.92, c (342.28, 235.57), 0.393 px.
  cv::FileStorage fs(kDir + "left_intrinsics.yml", cv::FileStorage::READ);
  cv::Mat K_cv, d_cv;
  fs["camera_matrix"] >> K_cv;
  fs["distortion_coefficients"] >> d_cv;
  const double rms_cv = fs["avg_reprojection_error"];
  EXPECT_NEAR(c.K(0, 0), K_cv.at<double>(0, 0), 0.01 * K_cv.at<double>(0, 0));
  EXPECT_NEAR(c.K(0, 2), K_cv.at<double>(0, 2), 0.01 * K_cv.at<double>(0, 2));
  EXPECT_NEAR(c.K(1, 2), K_cv.at<double>(1, 2), 0.01 * K_cv.at<double>(1, 2));
  EXPECT_NEAR(c.rms_px, rms_cv, 0.05);
  EXPECT_NEAR(c.distortion[0], d_cv.at<double>(0), 0.05);  // k1 -0.266: the strong barrel
  // The images' views turn by tens of degrees.
  EXPECT_GT(c.view_spread_deg, 30);
}

TEST(Intrinsics, TheAdaptiveCornerWindowFitsTighterThanTheSamplesFixedOne) {
  const Intrinsics fixed = calibrate_intrinsics(left_views(), kBoard);
  const Intrinsics adaptive = calibrate_intrinsics(detect_all(left_images()), kBoard);
  std::printf("RMS: fixed window %.3f px, adaptive %.3f px; fx %.2f against %.2f\n", fixed.rms_px, adaptive.rms_px,
              fixed.K(0, 0), adaptive.K(0, 0));
  EXPECT_LT(adaptive.rms_px, 0.6 * fixed.rms_px);
  EXPECT_NEAR(adaptive.K(0, 0), 537.0, 0.01 * 537.0);  // ViSP's, still within 1 %
  EXPECT_NEAR(adaptive.K(1, 1), 537.4, 0.01 * 537.4);
}

TEST(Intrinsics, SigmasAgreeWithOpenCVsOwnUpToItsCountOfResiduals) {
  const Intrinsics c = calibrate_intrinsics(left_views(), kBoard);
  // OpenCV's extended calibrateCamera reports standard deviations by its own route. It scales the
  // inverse normal matrix by |residuals|^2 / (points - unknowns), where each point gives two
  // residuals; ours by / (2 points - unknowns), the residuals' variance. Past that factor the two
  // must agree closely.
  std::vector<std::vector<cv::Point3f>> obj;
  std::vector<std::vector<cv::Point2f>> img;
  for (const auto& v : left_views()) obj.push_back(kBoard.corners_mm()), img.push_back(v.corners_px);
  cv::Mat K, d, std_intr, std_extr, per_view;
  std::vector<cv::Mat> r, t;
  cv::calibrateCamera(obj, img, c.image_size, K, d, r, t, std_intr, std_extr, per_view);
  const double points = 13 * 54, unknowns = 9 + 6 * 13;
  const double factor = std::sqrt((points - unknowns) / (2 * points - unknowns));
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(c.sigma_K[i], factor * std_intr.at<double>(i), 0.02 * c.sigma_K[i]) << i;
  for (int i = 0; i < 5; ++i)
    EXPECT_NEAR(c.sigma_distortion[i], factor * std_intr.at<double>(4 + i), 0.02 * c.sigma_distortion[i]) << i;
  // Sizes that mean something: a fraction of a percent of f, sub-pixel for the centre.
  EXPECT_GT(c.sigma_K[0], 0.1);
  EXPECT_LT(c.sigma_K[0], 5.0);
  EXPECT_LT(c.sigma_K[2], 3.0);
  EXPECT_EQ(c.view_rms_px.size(), 13u);
  // The view OpenCV's file names worst (left02, 1.18 px) is ours too.
  EXPECT_EQ(std::max_element(c.view_rms_px.begin(), c.view_rms_px.end()) - c.view_rms_px.begin(), 1);
}

TEST(Intrinsics, FixedAspectRatioReproducesOpenCVsFile) {
  IntrinsicsOptions o;
  o.fix_aspect_ratio = true;
  const Intrinsics c = calibrate_intrinsics(left_views(), kBoard, o);
  cv::FileStorage fs(kDir + "left_intrinsics.yml", cv::FileStorage::READ);
  cv::Mat K_cv;
  fs["camera_matrix"] >> K_cv;
  EXPECT_DOUBLE_EQ(c.K(0, 0), c.K(1, 1));
  // OpenCV's sample also refines the corners with cornerSubPix(11x11): the same figures to a
  // fraction of a pixel.
  EXPECT_NEAR(c.K(0, 0), K_cv.at<double>(0, 0), 0.5);
  EXPECT_NEAR(c.K(0, 2), K_cv.at<double>(0, 2), 0.5);
  EXPECT_NEAR(c.K(1, 2), K_cv.at<double>(1, 2), 0.5);
  // The file's corners came from an older OpenCV release's detector: its 0.393 px against our
  // 0.409 px, within the 0.05 px.
  EXPECT_NEAR(c.rms_px, double(fs["avg_reprojection_error"]), 0.05);
  EXPECT_DOUBLE_EQ(c.sigma_K[1], c.sigma_K[0]);
}

TEST(Intrinsics, TooFewViewsNamesTheCountAndWhatToDo) {
  std::vector<BoardView> three(left_views().begin(), left_views().begin() + 3);
  const std::string m = message_of([&] { calibrate_intrinsics(three, kBoard); });
  EXPECT_NE(m.find("too few views"), std::string::npos) << m;
  EXPECT_NE(m.find("found in 3 image(s), at least 4"), std::string::npos) << m;
}

TEST(Intrinsics, WrongBoardSizeIsCaughtWhereTheDetectorFindsPartOfTheBoard) {
  // An 8x6 pattern lies inside the 9x6 board: the detector finds it in some images. The board
  // then visibly continues past the corners found, which the check sees.
  const Board wrong{8, 6, 25.0};
  const auto views = detect_all({kDir + "left01.jpg", kDir + "left03.jpg", kDir + "left12.jpg"}, wrong);
  int found = 0;
  for (const auto& v : views) {
    found += v.found;
    if (v.found) EXPECT_EQ(v.continues_along, "columns") << v.source;
  }
  EXPECT_GT(found, 0);
  const std::string m = message_of([&] { calibrate_intrinsics(views, wrong); });
  EXPECT_NE(m.find("wrong board size: in "), std::string::npos) << m;
  EXPECT_NE(m.find("continues past the 8x6 inner corners given (it has more columns)"), std::string::npos) << m;
  EXPECT_NE(m.find("--board COLUMNSxROWS"), std::string::npos) << m;
  // The right size never trips it.
  for (const auto& v : left_views()) EXPECT_EQ(v.continues_along, "") << v.source;
  // Nor does a 9x5 part go unnoticed (more rows).
  const auto rows_short = detect_all({kDir + "left01.jpg", kDir + "left03.jpg", kDir + "left12.jpg"}, Board{9, 5, 25});
  for (const auto& v : rows_short)
    if (v.found) EXPECT_EQ(v.continues_along, "rows") << v.source;
}

TEST(Intrinsics, ABoardLargerThanTheOneShownIsFoundNowhereAndSaysCheckBoard) {
  const Board wrong{10, 7, 25.0};
  const auto views = detect_all({kDir + "left01.jpg", kDir + "left03.jpg"}, wrong);
  for (const auto& v : views) EXPECT_FALSE(v.found) << v.source;
  const std::string m = message_of([&] { calibrate_intrinsics(views, wrong); });
  EXPECT_NE(m.find("no 10x7 chessboard found in any of the 2 images"), std::string::npos) << m;
  EXPECT_NE(m.find("left01.jpg"), std::string::npos) << m;
  EXPECT_NE(m.find("check --board"), std::string::npos) << m;
}

TEST(Intrinsics, AnImageWithoutTheBoardIsSkippedAndListed) {
  std::vector<BoardView> views = left_views();
  // A real image with no board in it: a uniform patch of left01's background would do; a black
  // frame is simplest.
  views.push_back(detect_board(cv::Mat::zeros(480, 640, CV_8U), kBoard, "black.png"));
  const Intrinsics c = calibrate_intrinsics(views, kBoard);
  EXPECT_EQ(c.views_used.size(), 13u);
  ASSERT_EQ(c.views_without_board.size(), 1u);
  EXPECT_EQ(c.views_without_board[0], "black.png");
}

TEST(Intrinsics, ViewsAllAlikeAreRefusedAsDegenerate) {
  // Four views of one pose (left01 four times, its corners jittered a little as four shots of a
  // still board would be): the board never turns.
  std::vector<BoardView> same;
  cv::RNG rng(7);
  for (int k = 0; k < 4; ++k) {
    BoardView v = left_views()[0];
    for (auto& p : v.corners_px) p += cv::Point2f(float(rng.gaussian(0.1)), float(rng.gaussian(0.1)));
    v.source = "left01_shot" + std::to_string(k);
    same.push_back(v);
  }
  const std::string m = message_of([&] { calibrate_intrinsics(same, kBoard); });
  EXPECT_NE(m.find("views all alike (degenerate)"), std::string::npos) << m;
  EXPECT_NE(m.find("tilt the board"), std::string::npos) << m;
}

TEST(Intrinsics, BadBoardAndUnreadableImageAreNamed) {
  EXPECT_NE(message_of([] { Board{6, 6, 25}.check(); }).find("square board"), std::string::npos);
  EXPECT_NE(message_of([] { Board{9, 6, 0}.check(); }).find("square size must be positive"), std::string::npos);
  EXPECT_NE(message_of([] { detect_board_in_file(kDir + "no_such.jpg", kBoard); }).find("no_such.jpg: cannot be read"),
            std::string::npos);
}

}  // namespace
}  // namespace semtwin::calibration
