#include "features/evaluation.hpp"

#include <opencv2/features2d.hpp>
#include <Eigen/Geometry>
#include <fstream>

#include "core/error.hpp"

namespace semtwin {

std::vector<cv::KeyPoint> to_keypoints(const std::vector<Feature>& features) {
  std::vector<cv::KeyPoint> out;
  out.reserve(features.size());
  for (const Feature& f : features) {
    out.emplace_back(static_cast<float>(f.x), static_cast<float>(f.y), static_cast<float>(7.5 * f.scale),
                     static_cast<float>(f.angle), f.response, f.octave, f.laplacian);
  }
  return out;
}

Eigen::Matrix3d read_homography(const std::string& path) {
  std::ifstream in(path);
  Eigen::Matrix3d h;
  for (int i = 0; i < 9; ++i) {
    if (!(in >> h(i / 3, i % 3))) throw Error("cannot read a 3x3 homography from '" + path + "'");
  }
  return h;
}

cv::Mat to_mat(const GrayImage& image) {
  cv::Mat m(image.height(), image.width(), CV_8U);
  for (int y = 0; y < image.height(); ++y)
    for (int x = 0; x < image.width(); ++x) m.at<std::uint8_t>(y, x) = cv::saturate_cast<std::uint8_t>(image.at(x, y));
  return m;
}

double repeatability(const GrayImage& image1, const GrayImage& image2, const Eigen::Matrix3d& h,
                     const std::vector<Feature>& features1, const std::vector<Feature>& features2) {
  std::vector<cv::KeyPoint> k1 = to_keypoints(features1), k2 = to_keypoints(features2);
  cv::Mat hm(3, 3, CV_64F);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) hm.at<double>(i, j) = h(i, j);
  float rep = 0;
  int correspondences = 0;
  cv::evaluateFeatureDetector(to_mat(image1), to_mat(image2), hm, &k1, &k2, rep, correspondences);
  return rep;
}

int correct_matches(const std::vector<Feature>& features1, const std::vector<Feature>& features2,
                    const std::vector<Match>& matches, const Eigen::Matrix3d& h, double pixels) {
  int correct = 0;
  for (const Match& m : matches) {
    const Feature& a = features1[m.query];
    const Feature& b = features2[m.train];
    const Eigen::Vector3d p = h * Eigen::Vector3d(a.x, a.y, 1.0);
    if ((p.hnormalized() - Eigen::Vector2d(b.x, b.y)).norm() <= pixels) ++correct;
  }
  return correct;
}

}  // namespace semtwin
