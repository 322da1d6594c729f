#include "features/surf.hpp"

#include <algorithm>
#include <functional>
#include <string>

#include "core/error.hpp"
#include "features/descriptor.hpp"
#include "features/fast_hessian.hpp"
#include "features/orientation.hpp"
#include "core/parallel.hpp"
#include "image/integral_image.hpp"

namespace semtwin {

namespace {

IntegralImage integral_for(const GrayImage& image, const SurfOptions& options) {
  if (image.width() < 9 || image.height() < 9) {
    throw InvalidInput("image of " + std::to_string(image.width()) + "x" + std::to_string(image.height()) +
                       " pixels is smaller than SURF's first 9x9 filter");
  }
  check_options(options, image.width(), image.height());
  return IntegralImage(image, detector_fraction_bits(options), detector_margin(options));
}

// Feature indices from top to bottom of the image. Orientation and description visit them in this
// order so that neighbouring features find the integral's rows still in cache; by response they
// would jump across the image and wait on memory (it measured a third slower).
std::vector<int> spatial_order(const std::vector<Feature>& features) {
  std::vector<int> order(features.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = static_cast<int>(k);
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    if (features[a].y != features[b].y) return features[a].y < features[b].y;
    return a < b;
  });
  return order;
}

// Orientation, in the order given (spatial_order's, or a subset of it).
void orient(const IntegralImage& integral, const SurfOptions& options, const std::vector<int>& order,
            std::vector<Feature>& features) {
  if (options.upright) return;
  parallel_for(static_cast<int>(order.size()), options.threads, [&](int begin, int end) {
    for (int k = begin; k < end; ++k) {
      Feature& f = features[order[k]];
      f.angle = dominant_orientation(integral, f.x, f.y, f.scale);
    }
  });
}

// Detection, then orientation and description of the features `wanted` accepts (null: all).
SurfFeatures detect_and_describe_some(const GrayImage& image, const SurfOptions& options,
                                      const std::function<bool(const Feature&)>* wanted) {
  const IntegralImage integral = integral_for(image, options);
  SurfFeatures result;
  result.features = detect_fast_hessian(integral, options);
  std::vector<int> order = spatial_order(result.features);
  if (wanted)
    order.erase(std::remove_if(order.begin(), order.end(), [&](int i) { return !(*wanted)(result.features[i]); }),
                order.end());
  orient(integral, options, order, result.features);
  const int n = static_cast<int>(result.features.size());
  result.descriptors.resize(n, options.extended ? 128 : 64);
  if (wanted) result.descriptors.setZero();
  parallel_for(static_cast<int>(order.size()), options.threads, [&](int begin, int end) {
    for (int k = begin; k < end; ++k) {
      const int i = order[k];
      describe(integral, result.features[i], options.extended, result.descriptors.row(i).data());
    }
  });
  return result;
}

}  // namespace

std::vector<Feature> detect(const GrayImage& image, const SurfOptions& options) {
  const IntegralImage integral = integral_for(image, options);
  std::vector<Feature> features = detect_fast_hessian(integral, options);
  orient(integral, options, spatial_order(features), features);
  return features;
}

SurfFeatures detect_and_describe(const GrayImage& image, const SurfOptions& options) {
  return detect_and_describe_some(image, options, nullptr);
}

SurfFeatures detect_and_describe_where(const GrayImage& image, const SurfOptions& options,
                                       const std::function<bool(const Feature&)>& wanted) {
  return detect_and_describe_some(image, options, &wanted);
}

}  // namespace semtwin
