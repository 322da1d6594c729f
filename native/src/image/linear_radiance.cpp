#include "image/linear_radiance.hpp"

#include <algorithm>
#include <array>

namespace semtwin {

cv::Mat linearised(const GrayImage& encoded, const ToneResponse& response, int x0, int y0, int x1, int y1) {
  if (x1 < 0) x1 = encoded.width();
  if (y1 < 0) y1 = encoded.height();
  x0 = std::clamp(x0, 0, encoded.width()), x1 = std::clamp(x1, x0, encoded.width());
  y0 = std::clamp(y0, 0, encoded.height()), y1 = std::clamp(y1, y0, encoded.height());
  // 16 entries per 8-bit level, linear in between: exact for 8-bit sources, and within a 16-bit
  // source's own resolution elsewhere.
  constexpr int kSteps = 255 * 16;
  static thread_local std::array<float, kSteps + 2> table;
  static thread_local ToneResponse cached{ToneResponse::Kind::linear, -1};
  if (cached.kind != response.kind || cached.gamma != response.gamma) {
    for (int i = 0; i <= kSteps + 1; ++i) table[i] = static_cast<float>(response.to_linear(std::min(i, kSteps) / 16.0));
    cached = response;
  }
  cv::Mat out(y1 - y0, x1 - x0, CV_32F);
  for (int y = y0; y < y1; ++y) {
    const float* in = encoded.row(y);
    float* o = out.ptr<float>(y - y0);
    for (int x = x0; x < x1; ++x) {
      const float s = (in[x] > 0 ? std::min(in[x], 255.0f) : 0.0f) * 16.0f;  // NaN reads as 0
      const int i = static_cast<int>(s);
      const float f = s - static_cast<float>(i);
      o[x - x0] = table[i] + f * (table[i + 1] - table[i]);
    }
  }
  return out;
}

}  // namespace semtwin
