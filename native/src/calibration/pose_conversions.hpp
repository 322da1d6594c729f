// OpenCV's (rvec, tvec) pose pairs <-> Eigen isometries, for the calibration units.
#pragma once

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

namespace semtwin::calibration {

Eigen::Isometry3d isometry_from_cv(const cv::Mat& rvec, const cv::Mat& tvec);
void cv_from_isometry(const Eigen::Isometry3d& pose, cv::Mat& rvec, cv::Mat& tvec);
// The rotation vector (axis times angle, radians) of R, and back.
Eigen::Vector3d rotation_vector(const Eigen::Matrix3d& R);
Eigen::Matrix3d rotation_from_vector(const Eigen::Vector3d& v);

}  // namespace semtwin::calibration
