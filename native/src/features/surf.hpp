// SURF, the one entry the rest of semtwin calls: detect, orient and describe.
//
//   semtwin::SurfOptions options;                 // threshold 16, 4 octaves x 4 layers
//   options.roi = {x, y, w, h};                   // optional: only where the marker can be
//   semtwin::SurfFeatures f = semtwin::detect_and_describe(image, options);
//   // f.features[i] goes with row i of f.descriptors
//
// Deterministic: the same image and options give the same features in the same order (by
// decreasing response), whatever options.threads is.
#pragma once

#include <functional>
#include <vector>

#include "features/feature.hpp"
#include "image/gray_image.hpp"

namespace semtwin {

struct SurfFeatures {
  std::vector<Feature> features;
  Descriptors descriptors;  // features.size() x (64 or 128)
};

// Throws InvalidInput for an image smaller than the 9x9 first filter, for options out of range,
// or for a roi that leaves the image.
SurfFeatures detect_and_describe(const GrayImage& image, const SurfOptions& options = {});

// The same detection, but only the features `wanted` accepts (judged on position and scale) are
// oriented and described; the others keep angle 0 and a zero descriptor row. For a caller that
// will look at only some of them: the tracker matches only features near a predicted point, about
// a quarter of those in its region, and orientation and description are most of SURF's time.
SurfFeatures detect_and_describe_where(const GrayImage& image, const SurfOptions& options,
                                       const std::function<bool(const Feature&)>& wanted);

// Detection (with orientation unless upright) but no descriptors, for evaluations of the detector.
std::vector<Feature> detect(const GrayImage& image, const SurfOptions& options = {});

}  // namespace semtwin
