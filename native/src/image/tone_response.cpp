#include "image/tone_response.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"

namespace semtwin {

ToneResponse ToneResponse::power(double gamma) {
  if (!(gamma > 0 && gamma <= 4)) throw InvalidInput("tone response: gamma must be in (0, 4], got " + std::to_string(gamma));
  return {Kind::gamma, gamma};
}

double ToneResponse::to_linear(double encoded_255) const {
  const double v = std::clamp(encoded_255 / 255.0, 0.0, 1.0);
  switch (kind) {
    case Kind::linear: return v;
    case Kind::srgb: return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4);
    case Kind::gamma: return std::pow(v, 1.0 / gamma);
  }
  return v;
}

double ToneResponse::to_encoded(double linear) const {
  const double v = std::clamp(linear, 0.0, 1.0);
  switch (kind) {
    case Kind::linear: return 255.0 * v;
    case Kind::srgb: return 255.0 * (v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1.0 / 2.4) - 0.055);
    case Kind::gamma: return 255.0 * std::pow(v, gamma);
  }
  return 255.0 * v;
}

std::string ToneResponse::describe() const {
  switch (kind) {
    case Kind::linear: return "linear";
    case Kind::srgb: return "sRGB";
    case Kind::gamma: return "gamma " + std::to_string(gamma);
  }
  return "?";
}

}  // namespace semtwin
