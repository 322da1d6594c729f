#include "calibration/pose_conversions.hpp"

#include <opencv2/calib3d.hpp>

namespace semtwin::calibration {

Eigen::Vector3d rotation_vector(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

Eigen::Matrix3d rotation_from_vector(const Eigen::Vector3d& v) {
  const double angle = v.norm();
  if (angle < 1e-300) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, v / angle).toRotationMatrix();
}

Eigen::Isometry3d isometry_from_cv(const cv::Mat& rvec, const cv::Mat& tvec) {
  cv::Mat r, t;
  rvec.convertTo(r, CV_64F);
  tvec.convertTo(t, CV_64F);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = rotation_from_vector({r.at<double>(0), r.at<double>(1), r.at<double>(2)});
  pose.translation() = Eigen::Vector3d(t.at<double>(0), t.at<double>(1), t.at<double>(2));
  return pose;
}

void cv_from_isometry(const Eigen::Isometry3d& pose, cv::Mat& rvec, cv::Mat& tvec) {
  const Eigen::Vector3d r = rotation_vector(pose.linear());
  const Eigen::Vector3d t = pose.translation();
  rvec = (cv::Mat_<double>(3, 1) << r.x(), r.y(), r.z());
  tvec = (cv::Mat_<double>(3, 1) << t.x(), t.y(), t.z());
}

}  // namespace semtwin::calibration
