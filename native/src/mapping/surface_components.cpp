#include "mapping/surface_components.hpp"

#include <algorithm>

namespace semtwin::mapping {

SurfaceComponents::SurfaceComponents(const MarkerSurface& surface, bool anisotropic)
    : surface_(surface),
      anisotropic_(anisotropic && surface.anisotropy.size() == surface.values.size()),
      step_(surface.blur_step_px2) {
  const std::size_t n = surface.size();
  first_.resize(n + 1);
  for (std::size_t i = 0; i < n; ++i) {
    first_[i] = static_cast<int>(group_.size());
    for (std::uint32_t bits = surface.active[i]; bits; bits &= bits - 1)
      group_.push_back(static_cast<std::uint8_t>(__builtin_ctz(bits)));
  }
  first_[n] = static_cast<int>(group_.size());
  levels_.resize(group_.size());
}

void SurfaceComponents::set_variance(double variance) {
  const int levels = surface_.levels, groups = surface_.groups;
  const double s = std::clamp(variance / step_, 0.0, levels - 1.0);
  const int k = std::min(static_cast<int>(s), levels - 2);
  f_ = s - k;
  if (k == k_) return;
  k_ = k;
  for (std::size_t i = 0; i + 1 < first_.size(); ++i) {
    const std::size_t at = (i * levels + k) * groups;
    const float* value = &surface_.values[at];
    const float* anisotropy = anisotropic_ ? &surface_.anisotropy[at] : nullptr;
    for (int e = first_[i]; e < first_[i + 1]; ++e) {
      const int g = group_[e];
      levels_[e] = {value[g], value[g + groups], anisotropy ? anisotropy[g] : 0.0f,
                    anisotropy ? anisotropy[g + groups] : 0.0f};
    }
  }
}

}  // namespace semtwin::mapping
