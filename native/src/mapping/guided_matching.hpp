// Matching guided by a predicted pose: a frame feature is compared only with the map features
// that the prediction puts near it. The marker's nine cubes look alike, so a global ratio test
// rejects most of their matches as ambiguous; where they are expected to appear tells them apart.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "features/matcher.hpp"
#include "features/surf.hpp"

namespace semtwin::mapping {

struct GuidedMatchOptions {
  double radius_px = 15;  // a map feature is a candidate within this distance of its prediction
  double ratio = 0.9;     // among the candidates, nearest < ratio * second nearest (Euclidean)
  bool mutual = true;
};

// `predicted_px` holds where each train feature should appear in the query image (2 x train
// count; columns with a NaN are never candidates). Pairs must share the Laplacian's sign.
std::vector<Match> match_guided(const SurfFeatures& query, const SurfFeatures& train, const Eigen::Matrix2Xd& predicted_px,
                                const GuidedMatchOptions& options = {});

}  // namespace semtwin::mapping
