// What SURF hands out: features, their options, and the pixel region detection may be limited to.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace semtwin {

// A rectangle of pixels [x, x + width) x [y, y + height). An empty region means the whole image.
struct Region {
  int x = 0;
  int y = 0;
  int width = 0;
  int height = 0;
  bool empty() const { return width <= 0 || height <= 0; }
};

struct SurfOptions {
  // Minimum determinant of the box-filter Hessian, each second derivative normalised by the filter
  // area (Bay et al.), on the 0-255 grey scale. OpenCV's SURF normalises each lobe by its own area,
  // which makes its determinants 20-30 times larger: its hessianThreshold 400 is about 16 here.
  // 28 with 6 layers keeps about as many features as 16 did with Bay's 4 (graf img1: 5064 / 4646).
  double hessian_threshold = 28.0;
  int octaves = 4;        // 1..6
  // Filter sizes per octave, >= 3 (maxima are sought in the inner ones). Bay use 4 (2 scales
  // searched per octave: 9, 15, 21, 27, ...); 6 searches 4 per octave (9 ... 39), whose finer scale
  // sampling is what makes features repeatable under zoom (docs/surf.md).
  int layers = 6;
  int initial_step = 1;   // sampling step of the first octave in pixels; doubles each octave
  bool upright = false;   // U-SURF: no orientation, angle 0
  bool extended = false;  // 128-dimensional descriptor instead of 64
  Region roi;             // only features whose position lies inside (empty: everywhere)
  // Optional width x height bytes, row-major, not owned: a feature is kept where it is nonzero.
  const std::uint8_t* mask = nullptr;
  // Threads for detection and description: 1 (default) runs inline; 0 uses every core.
  // Results do not depend on it.
  int threads = 1;
};

// An interest point. Positions follow OpenCV's convention (pixel centres at integers).
struct Feature {
  double x = 0.0;
  double y = 0.0;
  // Gaussian scale sigma of the interpolated filter: 1.2 for the 9x9 filter, 1.2 * L / 9 for L x L.
  // OpenCV's SURF gave cv::KeyPoint::size = L = 7.5 * sigma; to_keypoint() below does the same.
  double scale = 0.0;
  // Dominant orientation in degrees [0, 360), measured from +x towards +y (clockwise on screen,
  // as cv::KeyPoint::angle); 0 for upright features.
  double angle = 0.0;
  float response = 0.0f;  // Hessian determinant at the detection sample
  int laplacian = 0;      // sign of the Hessian's trace: +1 dark blob on bright, -1 bright on dark
  int octave = 0;
  int layer = 0;
};

// One descriptor per row, float, unit length.
using Descriptors = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Filter side length L of a layer, as Bay et al. lay them out: 9, 15, 21, 27 in the first octave,
// 15, 27, 39, 51 in the second, and so on (the step doubles with the octave).
inline int filter_size(int octave, int layer) { return 3 * ((2 << octave) * (layer + 1) + 1); }

}  // namespace semtwin
