// The tone response recovered from frames the IR camera model makes of a real render
// (tests/data/marker_render_604x576.png as the scene's radiance) at known exposures, with the
// model's blur, vignetting, black level, noise, line jitter and quantisation all on.
#include "calibration/response_fit.hpp"

#include <gtest/gtest.h>

#include <functional>
#include <opencv2/imgcodecs.hpp>

#include "calibration/test_support.hpp"
#include "core/error.hpp"
#include "image/tone_response.hpp"
#include "sensor/ir_camera_model.hpp"

namespace semtwin::calibration {
namespace {

using test::message_of;

cv::Mat scene_radiance() {
  const cv::Mat encoded = cv::imread(std::string(SEMTWIN_TEST_DATA_DIR) + "/marker_render_604x576.png", cv::IMREAD_GRAYSCALE);
  EXPECT_FALSE(encoded.empty());
  cv::Mat linear(encoded.size(), CV_32F);
  const ToneResponse srgb = ToneResponse::srgb();
  for (int y = 0; y < encoded.rows; ++y)
    for (int x = 0; x < encoded.cols; ++x) linear.at<float>(y, x) = float(srgb.to_linear(encoded.at<std::uint8_t>(y, x)));
  return linear;
}

struct Bracket {
  std::vector<cv::Mat> frames;
  std::vector<double> exposures;
  std::vector<std::string> names;
};

Bracket bracket(double gamma, const std::vector<double>& exposures, std::uint64_t seed = 1) {
  const cv::Mat radiance = scene_radiance();
  Bracket b;
  for (std::size_t i = 0; i < exposures.size(); ++i) {
    IrCameraModel m;
    m.gamma = gamma;
    m.gain = exposures[i];
    m.seed = seed + i;
    b.frames.push_back(simulate_ir_capture(radiance, m));
    b.exposures.push_back(exposures[i]);
    b.names.push_back("exposure_" + std::to_string(exposures[i]));
  }
  return b;
}

TEST(ResponseFit, RecoversTheCameraModelsGammaAndBlackLevel) {
  for (double gamma : {0.45, 1.0 / 2.2, 0.7}) {
    const Bracket b = bracket(gamma, {0.5, 1, 2, 4, 8, 16});
    const ResponseFit f = fit_response(b.frames, b.exposures, b.names);
    std::printf("gamma %.4f: fitted %.4f +- %.4f, black %.4f, rms %.2f, %d pixels\n", gamma, f.gamma, f.sigma_gamma,
                f.black_level, f.rms_255, f.pixels_used);
    EXPECT_NEAR(f.gamma, gamma, 0.02);
    EXPECT_GT(f.sigma_gamma, 0);
    EXPECT_LT(f.sigma_gamma, 0.02);
    EXPECT_NEAR(f.black_level, 0.02, 0.01);  // the model's black level
    // The model's shot and read noise, added before its gamma: 6-8 code values at mid-grey.
    EXPECT_LT(f.rms_255, 10.0);
    EXPECT_GT(f.pixels_used, 1000);
  }
}

TEST(ResponseFit, BadBracketsAreRefusedWithWhatToDo) {
  Bracket b = bracket(0.45, {1, 1.2, 1.4});
  EXPECT_NE(message_of([&] { fit_response(b.frames, b.exposures, b.names); }).find("exposures all alike"),
            std::string::npos);
  b = bracket(0.45, {1, 4});
  EXPECT_NE(message_of([&] { fit_response(b.frames, b.exposures, b.names); }).find("too few frames: 2"),
            std::string::npos);
  b = bracket(0.45, {1, 4, 16});
  b.exposures[1] = -1;
  EXPECT_NE(message_of([&] { fit_response(b.frames, b.exposures, b.names); }).find("must be a positive number"),
            std::string::npos);
  b = bracket(0.45, {1, 4, 16});
  for (auto& f : b.frames) f.setTo(255);  // all clipped
  EXPECT_NE(message_of([&] { fit_response(b.frames, b.exposures, b.names); }).find("too few usable pixels"),
            std::string::npos);
}

}  // namespace
}  // namespace semtwin::calibration
