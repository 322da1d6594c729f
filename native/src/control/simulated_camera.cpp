#include "control/simulated_camera.hpp"

#include <cmath>

#include <opencv2/imgproc.hpp>

#include "core/error.hpp"

namespace semtwin::control {

SimulatedCamera::SimulatedCamera(const Setup& setup, SimulatedPlant& plant, const SimulatedCameraOptions& options)
    : plant_(plant), options_(options), painter_(setup, options.painter), moving_painter_(setup, options.moving_painter) {
  const double rate = options.frame_rate_hz > 0 ? options.frame_rate_hz : setup.camera.frame_rate_hz;
  if (!(rate > 0) || !(options.margin_px >= 0) || !(options.rerender_below_mm >= 0) || !(options.rerender_below_deg >= 0))
    throw InvalidInput("SimulatedCamera: the frame rate must be positive, the margin and re-render threshold not negative");
  period_s_ = 1.0 / rate;
}

GrayImage SimulatedCamera::next_frame() {
  plant_.wait_s(period_s_);
  const Configuration q = plant_.truth();
  const KinematicTree& tree = plant_.kinematics();
  const auto differs = [&](const std::optional<Configuration>& other) {
    if (!other) return true;
    for (int i = 0; i < tree.dof(); ++i) {
      const bool revolute = tree.joint(i).type == JointType::Revolute;
      double d = std::abs(q[i] - (*other)[i]);
      if (tree.joint(i).wraps) d = std::abs(std::remainder(d, 360.0));
      if (d > (revolute ? options_.rerender_below_deg : options_.rerender_below_mm)) return true;
    }
    return false;
  };
  const bool moving = differs(previous_q_);
  previous_q_ = q;
  if (differs(rendered_q_) || (!moving && rendered_moving_)) {
    const render::IrRenderer& painter = moving ? moving_painter_ : painter_;
    const std::optional<render::PixelBox> box = painter.marker_box(q, options_.margin_px);
    if (!box) throw Error("simulated camera: the marker is out of the camera's view at the plant's configuration");
    const render::IrRender view = painter.render(q, *box);
    rendered_moving_ = moving;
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
