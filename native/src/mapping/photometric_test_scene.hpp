// For tests of the photometric step and its units: the reference marker about 100 mm in front of
// the chamber's IR camera, drawn (test_drawing.hpp), its template, and frames of it as a camera
// with more blur, another gain and black level and a gamma records them.
#pragma once

#include <optional>
#include <string>

#include <opencv2/core.hpp>

#include "geometry/camera.hpp"
#include "geometry/pose.hpp"
#include "image/gray_image.hpp"
#include "mapping/marker_model.hpp"
#include "mapping/photometric_alignment.hpp"
#include "mapping/photometric_frame.hpp"
#include "mapping/photometric_model.hpp"
#include "mapping/surface_components.hpp"
#include "mapping/test_drawing.hpp"
#include "setup/setup.hpp"

namespace semtwin::mapping::testing {

struct PhotometricScene {
  Setup setup;
  MarkerModel marker;
  geometry::Camera camera;
  // The marker about 100 mm in front, seen obliquely, as from the chamber's IR camera.
  geometry::Pose reference;

  PhotometricScene();
  // 8x supersampling: edges move in steps of 1/8 px or finer, below what the tests measure.
  Drawing draw(const geometry::Pose& pose, double noise = 0, unsigned seed = 1) const;
  // The template of the drawing at the reference pose (the drawing is linear).
  MarkerSurface surface() const;
  // What a camera with more blur, a gain of 0.8, a black level of 0.03 and a gamma (0.45 unless
  // said) records, with noise on the encoded values, in 8 bits.
  // blur_y < 0: as blur (isotropic); else the blur across the lines differs from along them.
  // gain_per_100px: the gain grows by this share every 100 px to the right (vignetting's slope).
  GrayImage capture(const geometry::Pose& pose, double blur, double noise, unsigned seed = 3, double blur_y = -1,
                    double gain_per_100px = 0, double gamma = 0.45) const;
  // The reference pose moved by `mm` and turned by `deg` (in a fixed, oblique direction).
  geometry::Pose moved(double mm, double deg) const;
};

// The photometric step's state as align_marker_surface sets it up, for the tests of its units: the
// scene's template, a frame of it, the window, the response frame and the gain's map, and the
// model at `start` with the initial blur and brightness. Not copyable (the components refer to
// the surface held here).
struct PhotometricProblem {
  MarkerSurface surface;
  PhotometricOptions options;
  geometry::Camera camera;
  SurfaceComponents components;
  photometric::FrameWindow window;
  std::optional<photometric::ResponseFrame> frame;
  std::optional<photometric::GainMap> map;
  photometric::ModelBounds bounds;
  photometric::SurfaceModel model;
  photometric::PixelTerms terms;

  // Throws std::runtime_error where align_marker_surface would give up before its first iteration.
  PhotometricProblem(const PhotometricScene& scene, const GrayImage& frame, const geometry::Pose& start,
                     const PhotometricOptions& options);
  PhotometricProblem(const PhotometricProblem&) = delete;
  PhotometricProblem& operator=(const PhotometricProblem&) = delete;
  // The pixels' terms at the current model (terms.count of them).
  void linearise();
};

// Alignment options for the frames `capture` gives: the set-up's gamma 0.45, the exponent fitted.
PhotometricOptions gamma_camera();

}  // namespace semtwin::mapping::testing
