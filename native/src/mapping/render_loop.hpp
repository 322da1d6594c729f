// Closing the loop on the virtual side: after a frame is mapped, the twin photographs itself at
// the new configuration, the frame is matched again against that picture, and the correction
// repeats until the configuration settles (comes back to one already rendered: quantised joints
// can alternate between two steps) or the renders run out. Near the right
// configuration the virtual and the captured views nearly coincide, so the features' positions
// no longer depend on the viewpoint they were seen from and the pose becomes exact.
//
// Then, optionally, the view the best pass against a render was matched against is refined: rendered again with
// other Monte Carlo seeds ("takes") and averaged in linear radiance, as a progressive renderer
// refines a still picture. A render's own noise moves the depth found; the search needs no clean
// render, only the final comparison does, so the extra samples go to that view alone.
#pragma once

#include <functional>
#include <vector>

#include "mapping/frame_mapper.hpp"

namespace semtwin::mapping {

struct VirtualView {
  GrayImage image;
  std::vector<std::uint8_t> marker_mask;  // width x height, nonzero on the marker (may be empty)
};

// Renders the twin's camera at a configuration (Cycles in Blender, a drawing in tests). `take`
// 0 is the render the loop searches with; take k > 0 is the same view again with its own
// Monte Carlo noise (seeds that no other take of it used). A noiseless renderer may ignore it.
using Renderer = std::function<VirtualView(const Configuration&, int take)>;

struct RenderLoopOptions {
  int max_renders = 3;
  // An estimate whose marker pose is within both of a configuration already rendered has
  // settled: rendering it again would give the same picture. Rotation counts on its own: a
  // tilt step turns the marker's faces against the illuminator while barely moving its origin.
  double settled_mm = 0.001;
  double settled_deg = 0.01;
  // Takes added to the best pass's view once the search has ended (0: none), averaged with it:
  // its noise variance falls to 1 / (1 + settled_takes). The frame is then matched once more.
  int settled_takes = 0;
  ReferenceMapOptions map;
};

struct RenderLoopResult {
  FrameResult frame;                    // the best of the passes (see render_loop.cpp: fits_better)
  std::vector<double> reprojection_px;  // per pass, the first without any new render
  std::vector<double> disparity;        // per pass, the photometric residual RMS (NaN: step not run)
  int renders = 0;                      // takes 0: the search's renders
  int takes = 0;                        // takes > 0 rendered (the passes after the search's)
};

// Whether `estimate` puts the marker within options.settled_mm and settled_deg of where `rendered`
// does.
bool has_settled(const KinematicTree& tree, const Configuration& rendered, const Configuration& estimate,
                 const RenderLoopOptions& options);

// Processes `frame` with `mapper`, then corrects it against renders at the estimate, then
// refines the view of the best pass against a render with options.settled_takes takes; the
// result is the pass against the refined view unless that one was lost or of a worse status than
// the best before. The mapper keeps the result's state and the reference map that gave it. A
// lost first pass renders nothing.
RenderLoopResult map_with_render_loop(FrameMapper& mapper, const GrayImage& frame, const Renderer& render,
                                      const RenderLoopOptions& options = {});

}  // namespace semtwin::mapping
