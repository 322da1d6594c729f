// Descriptor matching by sum of squared differences (Bay et al. 2008, equation 1), brute force.
//
// With Laplacian signs given, a feature is only compared with features of the same sign (a bright
// blob never matches a dark one): half the work and fewer wrong matches. The ratio test compares
// Euclidean distances, sqrt(SSD), of the nearest and second-nearest candidate, as Lowe's test and
// OpenCV's knnMatch users do. A brute-force scan beats a k-d tree in 64 dimensions at the few
// thousand features per image we see (measured in the benchmark), so there is no index.
#pragma once

#include <vector>

#include "features/feature.hpp"
#include "features/surf.hpp"

namespace semtwin {

struct MatchOptions {
  // Keep a match when nearest < ratio * second nearest (Euclidean); 1 keeps all nearest ones.
  double ratio = 0.8;
  // Keep only pairs that are each other's nearest neighbour.
  bool mutual = true;
  int threads = 1;  // 0: every core; results do not depend on it
};

struct Match {
  int query;       // row in the first set
  int train;       // row in the second set
  float distance;  // SSD between the two descriptors
};

// Matches in increasing query order. `query_signs` / `train_signs` are the Laplacian signs (+1/-1),
// or empty to compare everything with everything. Throws InvalidInput for descriptors of different
// widths, signs of the wrong length, non-finite values or a ratio outside (0, 1].
std::vector<Match> match_descriptors(const Descriptors& query, const Descriptors& train,
                                     const std::vector<int>& query_signs, const std::vector<int>& train_signs,
                                     const MatchOptions& options = {});

// The same for two feature sets, with their Laplacian signs.
std::vector<Match> match_descriptors(const SurfFeatures& query, const SurfFeatures& train,
                                     const MatchOptions& options = {});

}  // namespace semtwin
