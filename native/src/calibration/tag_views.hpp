// A square fiducial tag (AprilTag 36h11, as ViSP's eye-to-hand data set shows) found in an image:
// its four outer corners, for hand-eye calibration with a target that is not a chessboard.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "calibration/board_views.hpp"

namespace semtwin::calibration {

// The tag's outer corners in its own frame (origin at its centre, x right, y down as printed, z
// into the tag, mm), in OpenCV's aruco order: top-left, top-right, bottom-right, bottom-left.
std::vector<cv::Point3f> tag_corners_mm(double size_mm);

// Tag `id` of the AprilTag 36h11 family in an image file (id < 0: the one tag in view, whichever
// it is); found false when it is not seen. Throws InvalidInput when the file cannot be read, or
// when id < 0 and several tags are in view.
BoardView detect_apriltag_in_file(const std::string& path, int id);

}  // namespace semtwin::calibration
