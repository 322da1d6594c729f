#include "control/simulated_camera.hpp"

#include <cmath>

#include <opencv2/imgproc.hpp>

#include "core/error.hpp"

namespace semtwin::control {

SimulatedCamera::SimulatedCamera(const Setup& setup, SimulatedPlant& plant, const SimulatedCameraOptions& options)
    : plant_(plant), options_(options), painter_(setup, options.painter) {
  const double rate = options.frame_rate_hz > 0 ? options.frame_rate_hz : setup.camera.frame_rate_hz;
  if (!(rate > 0) || !(options.margin_px >= 0) || !(options.rerender_below >= 0))
    throw InvalidInput("SimulatedCamera: the frame rate must be positive, the margin and re-render threshold not negative");
  period_s_ = 1.0 / rate;
}

GrayImage SimulatedCamera::next_frame() {
  plant_.wait_s(period_s_);
  const Configuration q = plant_.truth();
  if (!rendered_q_ || ((q - *rendered_q_).cwiseAbs().maxCoeff() > options_.rerender_below)) {
    const std::optional<render::PixelBox> box = painter_.marker_box(q, options_.margin_px);
    if (!box) throw Error("simulated camera: the marker is out of the camera's view at the plant's configuration");
    const render::IrRender view = painter_.render(q, *box);
    const GrayImage& img = view.image;
    linear_ = cv::Mat(img.height(), img.width(), CV_32F);
    for (int y = 0; y < img.height(); ++y) {
      float* out = linear_.ptr<float>(y);
      const float* in = img.row(y);
      for (int x = 0; x < img.width(); ++x) {
        const double v = in[x] / 255.0;  // the render is sRGB-encoded: back to radiance
        out[x] = static_cast<float>(v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4));
      }
    }
    rendered_q_ = q;
    ++renders_;
  }
  cv::Mat scene = linear_;
  if (plant_.now_s() >= cover_from_s_) {
    scene = linear_.clone();
    const std::optional<render::PixelBox> marker = painter_.marker_box(q, 10.0);
    if (marker) scene(cv::Rect(marker->x0, marker->y0, marker->width(), marker->height())).setTo(0.25f);
  }
  IrCameraModel model = options_.camera;
  model.seed = options_.camera.seed * 1000003ULL + static_cast<std::uint64_t>(frames_) + 1;
  const cv::Mat captured = simulate_ir_capture(scene, model);
  ++frames_;
  cv::Mat bytes;
  if (captured.depth() == CV_8U) bytes = captured;
  else captured.convertTo(bytes, CV_8U, 1.0 / 257.0);
  return GrayImage::from_uint8(bytes.ptr<std::uint8_t>(0), bytes.cols, bytes.rows, static_cast<int>(bytes.step1()));
}

}  // namespace semtwin::control
