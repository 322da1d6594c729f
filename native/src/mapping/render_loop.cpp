#include "mapping/render_loop.hpp"

namespace semtwin::mapping {

RenderLoopResult map_with_render_loop(FrameMapper& mapper, const GrayImage& frame, const Renderer& render,
                                      const RenderLoopOptions& options) {
  const FrameMapper::State before = mapper.state();
  RenderLoopResult out;
  out.frame = mapper.process(frame);
  out.reprojection_px.push_back(out.frame.reprojection_px);
  if (out.frame.status == FrameStatus::lost) return out;

  FrameMapper::State best_state = mapper.state();
  ReferenceMap best_map = mapper.reference();
  FrameResult current = out.frame;
  for (int i = 0; i < options.max_renders; ++i) {
    const VirtualView view = render(current.joints);
    ++out.renders;
    mapper.set_reference(build_reference_map(view.image, view.marker_mask, mapper.marker(), mapper.camera(),
                                             mapper.kinematic_pose(current.joints), options.map));
    mapper.restore(before);
    const FrameResult next = mapper.process(frame);
    if (next.status == FrameStatus::lost) break;
    out.reprojection_px.push_back(next.reprojection_px);
    const KinematicTree& tree = mapper.kinematics();
    const double moved = (tree.chamber_from_frame("marker", next.joints).translation() -
                          tree.chamber_from_frame("marker", current.joints).translation()).norm();
    current = next;
    if (next.reprojection_px <= out.frame.reprojection_px || next.status < out.frame.status) {
      out.frame = next;
      best_state = mapper.state();
      best_map = mapper.reference();
    }
    if (moved < options.settled_mm) break;
  }
  mapper.set_reference(std::move(best_map));
  mapper.restore(best_state);
  return out;
}

}  // namespace semtwin::mapping
