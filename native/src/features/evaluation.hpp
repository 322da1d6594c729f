// Measuring features against ground truth, the way the Oxford benchmark does (for tests and the
// benchmark; the pipeline itself does not need it).
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "features/matcher.hpp"
#include "features/surf.hpp"

namespace semtwin {

// cv::KeyPoint with OpenCV SURF's size convention: size = filter side L = 7.5 sigma (so the region
// cv::evaluateFeatureDetector compares has radius size / 2 = 3.75 sigma); class_id holds the
// Laplacian sign.
std::vector<cv::KeyPoint> to_keypoints(const std::vector<Feature>& features);

// A 3x3 homography from an Oxford H1toNp text file; throws Error if unreadable.
Eigen::Matrix3d read_homography(const std::string& path);

// Repeatability (40 % overlap error) as cv::evaluateFeatureDetector measures it, to the bit: the
// same regions, overlaps counted on the same grid with the same arithmetic, the same one-to-one
// assignment. It only skips the pairs whose overlap provably cannot reach the threshold (bounds on
// a grid's point count in a convex region), which is most of OpenCV's time, and finds the pairs
// near each region without trying all of them. Results are the same (evaluation_test.cpp compares
// them).
double repeatability(const GrayImage& image1, const GrayImage& image2, const Eigen::Matrix3d& h,
                     const std::vector<Feature>& features1, const std::vector<Feature>& features2);

// The same figure by cv::evaluateFeatureDetector itself (the peer repeatability() reproduces).
double repeatability_by_opencv(const GrayImage& image1, const GrayImage& image2, const Eigen::Matrix3d& h,
                               const std::vector<Feature>& features1, const std::vector<Feature>& features2);

// How many matches put feature 2 within `pixels` of where H takes feature 1.
int correct_matches(const std::vector<Feature>& features1, const std::vector<Feature>& features2,
                    const std::vector<Match>& matches, const Eigen::Matrix3d& h, double pixels = 3.0);

// An 8-bit cv::Mat copy of the image (values rounded and clamped).
cv::Mat to_mat(const GrayImage& image);

}  // namespace semtwin
