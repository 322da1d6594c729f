// The twin's IR camera rendered natively, in milliseconds, for live mapping: the set-up's solids
// ray-cast at a configuration, diffuse shading from the set-up's lights with their shadows, in
// Cycles' light units (optionally one diffuse bounce), filtered by the same Blackman-Harris pixel filter as
// the twin's Cycles renders and encoded as they are (sRGB). docs/live.md measures what it costs
// against Cycles.
//
//   IrRenderer renderer(setup);
//   IrRender view = renderer.render_marker_box(q);   // view.image, view.marker_mask
#pragma once

#include <array>
#include <optional>
#include <vector>

#include "geometry/camera.hpp"
#include "image/gray_image.hpp"
#include "kinematics/kinematic_tree.hpp"
#include "setup/setup.hpp"

namespace semtwin::render {

struct PixelBox {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // x1, y1 exclusive
  int width() const { return x1 - x0; }
  int height() const { return y1 - y0; }
};

struct IrRenderOptions {
  int pixel_samples = 4;          // per axis and pixel, jittered: the radiance grid the filter takes
  int edge_samples = 4;           // per axis and grid cell again, where a pixel sees several faces
  int light_samples = 3;          // per axis, over an area light (and a sized point light's disc)
  int bounce_samples = 4;         // per axis, directions of one diffuse bounce (0: none)
  // The bounce's share. Cycles' renders of the twin lie between none and one full bounce of this
  // model (against the marker boxes Cycles rendered at five configurations, single captured
  // frames mapped: depth +200..+315 um with none, -130..-290 um with all, -21..+116 um, as Cycles'
  // own references' -75..+50 um, with half; docs/live.md).
  double bounce_gain = 0.5;
  // The bounce's strata shifted per shading point (Cranley-Patterson rotation) instead of one fixed
  // pattern. Off: its noise is frozen into each render, a depth error that changes from one
  // configuration to the next (sd 47 um between a 2x2 painter and these references, 24 um with the
  // fixed pattern), which a registration cannot take off; on Cycles frames neither is the closer
  // (bounce_gain 2.0 with it; docs/mapping.md).
  bool bounce_rotation = false;
  // Blackman-Harris over this full width. The twin's Cycles renders set a width of 1.5 px, which
  // Cycles doubles for this filter (so that it looks as wide as its Gaussian of the same width):
  // edges in its renders rise over about 2 px.
  double filter_width_px = 3.0;
  double marker_margin_px = 40;   // the marker's box: its outline plus the descriptors' reach
  int threads = 1;                // rows split among this many threads
};

struct IrRender {
  GrayImage image;                        // full frame, 0-255, sRGB-encoded; black outside `region`
  std::vector<std::uint8_t> marker_mask;  // 1 where the pixel's centre sees the marker's body
  PixelBox region;
};

class IrRenderer {
 public:
  // Throws InvalidInput for options out of range.
  explicit IrRenderer(const Setup& setup, const IrRenderOptions& options = {});

  // The region at configuration q (validated: out-of-range joints throw InvalidInput).
  IrRender render(const Configuration& q, const PixelBox& region) const;
  // The box around the marker only, as the twin's marker-only Cycles references; throws
  // InvalidInput when the marker is not in front of the camera.
  IrRender render_marker_box(const Configuration& q) const;
  // The marker's plate and cubes projected, grown by the margin, clamped to the frame; nullopt
  // when part of it is behind the camera or it is outside the frame.
  std::optional<PixelBox> marker_box(const Configuration& q, double margin_px) const;

  const KinematicTree& kinematics() const { return tree_; }

 private:
  Setup setup_;
  KinematicTree tree_;
  geometry::Camera camera_;
  IrRenderOptions options_;
  int marker_body_ = -1;
};

}  // namespace semtwin::render
