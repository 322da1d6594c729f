#include "image/radiance_mean.hpp"

#include <string>

#include "core/error.hpp"

namespace semtwin {

RadianceMean::RadianceMean(const ToneResponse& response) : response_(response) {}

void RadianceMean::add(const GrayImage& picture) {
  if (picture.empty()) throw InvalidInput("RadianceMean: the picture is empty");
  if (count_ == 0) {
    width_ = picture.width();
    height_ = picture.height();
    sum_.assign(static_cast<std::size_t>(width_) * height_, 0.0);
  } else if (picture.width() != width_ || picture.height() != height_) {
    throw InvalidInput("RadianceMean: a " + std::to_string(picture.width()) + "x" + std::to_string(picture.height()) +
                       " picture cannot join the mean of " + std::to_string(width_) + "x" + std::to_string(height_) +
                       " ones");
  }
  // Decoded exactly (no table): the pictures are few, and their mean is the reference's.
  const float* p = picture.data();
  for (std::size_t i = 0; i < sum_.size(); ++i) sum_[i] += response_.to_linear(p[i]);
  ++count_;
}

GrayImage RadianceMean::encoded() const {
  if (count_ == 0) throw InvalidInput("RadianceMean: no picture has been added");
  GrayImage out(width_, height_);
  float* o = out.data();
  for (std::size_t i = 0; i < sum_.size(); ++i) o[i] = static_cast<float>(response_.to_encoded(sum_[i] / count_));
  return out;
}

}  // namespace semtwin
