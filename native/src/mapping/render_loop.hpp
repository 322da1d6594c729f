// Closing the loop on the virtual side: after a frame is mapped, the twin photographs itself at
// the new configuration, the frame is matched again against that picture, and the correction
// repeats until the configuration settles or the disparity stops improving. Near the right
// configuration the virtual and the captured views nearly coincide, so the features' positions
// no longer depend on the viewpoint they were seen from and the pose becomes exact.
#pragma once

#include <functional>
#include <vector>

#include "mapping/frame_mapper.hpp"

namespace semtwin::mapping {

struct VirtualView {
  GrayImage image;
  std::vector<std::uint8_t> marker_mask;  // width x height, nonzero on the marker (may be empty)
};

// Renders the twin's camera at a configuration (Cycles in Blender, a drawing in tests).
using Renderer = std::function<VirtualView(const Configuration&)>;

struct RenderLoopOptions {
  int max_renders = 3;
  double settled_mm = 0.001;  // the marker moved less than this between corrections: done
  ReferenceMapOptions map;
};

struct RenderLoopResult {
  FrameResult frame;                    // the best of the passes (see render_loop.cpp: fits_better)
  std::vector<double> reprojection_px;  // per pass, the first without any new render
  std::vector<double> disparity;        // per pass, the photometric residual RMS (NaN: step not run)
  int renders = 0;
};

// Processes `frame` with `mapper`, then corrects it against renders at the estimate. The mapper
// keeps the best pass's state and the reference map that gave it. A lost first pass renders
// nothing.
RenderLoopResult map_with_render_loop(FrameMapper& mapper, const GrayImage& frame, const Renderer& render,
                                      const RenderLoopOptions& options = {});

}  // namespace semtwin::mapping
