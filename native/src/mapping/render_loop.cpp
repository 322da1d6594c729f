#include "mapping/render_loop.hpp"

#include <algorithm>
#include <limits>
#include <optional>
#include <utility>

#include "geometry/pose.hpp"
#include "image/radiance_mean.hpp"

namespace semtwin::mapping {
namespace {

// Which of two passes fits the frame better: a better status first; then, when both ran the
// photometric step, the smaller photometric residual (the disparity between the frame and the
// twin's render, warped to the pose: what the final pose minimises); else the features'
// reprojection. The features' reprojection is a poor judge between passes that both ran the
// photometric step: it is set by the features' localisation, tenths of a pixel, and would keep
// a pass against a distant render whose depth is tens of µm worse.
bool fits_better(const FrameResult& a, const FrameResult& b) {
  if (a.status != b.status) return a.status < b.status;
  if (a.surface_pixels > 0 && b.surface_pixels > 0) return a.photometric_rms <= b.photometric_rms;
  return a.reprojection_px <= b.reprojection_px;
}

double disparity(const FrameResult& r) {
  return r.surface_pixels > 0 ? r.photometric_rms : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

bool has_settled(const KinematicTree& tree, const Configuration& rendered, const Configuration& estimate,
                 const RenderLoopOptions& options) {
  const KinematicTree::Displacement d = tree.displacement("marker", rendered, estimate);
  return d.mm < options.settled_mm && d.deg < options.settled_deg;
}

RenderLoopResult map_with_render_loop(FrameMapper& mapper, const GrayImage& frame, const Renderer& render,
                                      const RenderLoopOptions& options) {
  const FrameMapper::State before = mapper.state();
  RenderLoopResult out;
  out.frame = mapper.process(frame);
  out.reprojection_px.push_back(out.frame.reprojection_px);
  out.disparity.push_back(disparity(out.frame));
  if (out.frame.status == FrameStatus::lost) return out;

  FrameMapper::State best_state = mapper.state();
  ReferenceMap best_map = mapper.reference();
  std::optional<std::pair<Configuration, VirtualView>> best_view;  // the render of the best rendered pass
  FrameResult best_rendered;
  auto match_against = [&](const Configuration& q, const GrayImage& image, const std::vector<std::uint8_t>& mask) {
    mapper.set_reference(build_reference_map(image, mask, mapper.marker(), mapper.camera(), mapper.kinematic_pose(q),
                                             options.map));
    mapper.restore(before);
    const FrameResult next = mapper.process(frame);
    if (next.status != FrameStatus::lost) {
      out.reprojection_px.push_back(next.reprojection_px);
      out.disparity.push_back(disparity(next));
    }
    return next;
  };

  FrameResult current = out.frame;
  std::vector<Configuration> rendered;
  for (int i = 0; i < options.max_renders; ++i) {
    const Configuration q = current.joints;
    const VirtualView view = render(q, 0);
    rendered.push_back(q);
    ++out.renders;
    const FrameResult next = match_against(q, view.image, view.marker_mask);
    if (next.status == FrameStatus::lost) break;
    current = next;
    // The view to refine is the best of the renders', even when the mapper's own map fit better:
    // a render far from the estimate can win on its noise alone, and the takes remove that.
    if (!best_view || fits_better(next, best_rendered)) {
      best_rendered = next;
      best_view.emplace(q, view);
    }
    if (fits_better(next, out.frame)) {
      out.frame = next;
      best_state = mapper.state();
      best_map = mapper.reference();
    }
    const bool seen = std::any_of(rendered.begin(), rendered.end(), [&](const Configuration& r) {
      return has_settled(mapper.kinematics(), r, next.joints, options);
    });
    if (seen) break;
  }

  if (best_view && options.settled_takes > 0) {
    const auto& [q, view] = *best_view;
    RadianceMean mean(options.map.surface.render_response);  // the encoding the map reads renders in
    mean.add(view.image);
    for (int take = 1; take <= options.settled_takes; ++take) {
      const VirtualView again = render(q, take);
      ++out.takes;
      mean.add(again.image);
    }
    // Matched once, against the mean of all the takes: the passes between would cost as little
    // but could only be reported, never kept (each is noisier than the last).
    const FrameResult refined = match_against(q, mean.encoded(), view.marker_mask);
    if (refined.status != FrameStatus::lost && refined.status <= out.frame.status) {
      out.frame = refined;
      best_state = mapper.state();
      best_map = mapper.reference();
    }
  }
  mapper.set_reference(std::move(best_map));
  mapper.restore(best_state);
  return out;
}

}  // namespace semtwin::mapping
