#include "calibration/tag_views.hpp"

#include <opencv2/aruco.hpp>
#include <opencv2/imgcodecs.hpp>

#include "core/error.hpp"

namespace semtwin::calibration {

std::vector<cv::Point3f> tag_corners_mm(double size_mm) {
  const float h = static_cast<float>(size_mm / 2);
  return {{-h, -h, 0}, {h, -h, 0}, {h, h, 0}, {-h, h, 0}};
}

BoardView detect_apriltag_in_file(const std::string& path, int id) {
  const cv::Mat image = cv::imread(path, cv::IMREAD_GRAYSCALE);
  if (image.empty()) throw InvalidInput(path + ": cannot be read as an image");
  const cv::Ptr<cv::aruco::Dictionary> family = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_APRILTAG_36h11);
  cv::Ptr<cv::aruco::DetectorParameters> params = cv::aruco::DetectorParameters::create();
  // Four points a view need sub-pixel corners. The AprilTag refinement (edges fitted, corners
  // intersected) put ViSP's eye-to-hand camera 0.7 mm from ViSP's result, saddle-point refinement
  // (made for chessboards, biased on a tag's L-shaped corners) 1.8 mm, none 1.9 mm.
  params->cornerRefinementMethod = cv::aruco::CORNER_REFINE_APRILTAG;
  std::vector<std::vector<cv::Point2f>> corners;
  std::vector<int> ids;
  cv::aruco::detectMarkers(image, family, corners, ids, params);
  BoardView view;
  view.source = path;
  view.image_size = image.size();
  if (id < 0 && ids.size() > 1)
    throw InvalidInput(path + ": " + std::to_string(ids.size()) + " tags in view: name the calibration tag's id");
  for (std::size_t i = 0; i < ids.size(); ++i)
    if (ids[i] == id || id < 0) {
      view.found = true;
      view.corners_px = corners[i];
    }
  return view;
}

}  // namespace semtwin::calibration
