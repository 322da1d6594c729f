#include "mapping/guided_matching.hpp"

#include <cmath>
#include <limits>

#include "core/error.hpp"

namespace semtwin::mapping {

std::vector<Match> match_guided(const SurfFeatures& query, const SurfFeatures& train, const Eigen::Matrix2Xd& predicted_px,
                                const GuidedMatchOptions& o) {
  const std::size_t nq = query.features.size(), nt = train.features.size();
  if (predicted_px.cols() != static_cast<Eigen::Index>(nt))
    throw InvalidInput("match_guided: one prediction per train feature is needed");
  if (nq && nt && query.descriptors.cols() != train.descriptors.cols())
    throw InvalidInput("match_guided: descriptors of different lengths");
  constexpr float kInf = std::numeric_limits<float>::infinity();
  const double r2 = o.radius_px * o.radius_px;
  std::vector<int> best_train(nq, -1), best_query(nt, -1);
  std::vector<float> best_q(nq, kInf), second_q(nq, kInf), best_t(nt, kInf);
  for (std::size_t t = 0; t < nt; ++t) {
    const Eigen::Vector2d p = predicted_px.col(static_cast<Eigen::Index>(t));
    if (!p.allFinite()) continue;
    for (std::size_t q = 0; q < nq; ++q) {
      const Feature& f = query.features[q];
      if (f.laplacian != train.features[t].laplacian) continue;
      const double dx = f.x - p.x(), dy = f.y - p.y();
      if (dx * dx + dy * dy > r2) continue;
      const float ssd = (query.descriptors.row(static_cast<Eigen::Index>(q)) -
                         train.descriptors.row(static_cast<Eigen::Index>(t))).squaredNorm();
      if (ssd < best_q[q]) {
        second_q[q] = best_q[q];
        best_q[q] = ssd;
        best_train[q] = static_cast<int>(t);
      } else if (ssd < second_q[q]) {
        second_q[q] = ssd;
      }
      if (ssd < best_t[t]) best_t[t] = ssd, best_query[t] = static_cast<int>(q);
    }
  }
  std::vector<Match> out;
  for (std::size_t q = 0; q < nq; ++q) {
    const int t = best_train[q];
    if (t < 0) continue;
    if (std::isfinite(second_q[q]) && std::sqrt(best_q[q]) >= o.ratio * std::sqrt(second_q[q])) continue;
    if (o.mutual && best_query[t] != static_cast<int>(q)) continue;
    out.push_back({static_cast<int>(q), t, best_q[q]});
  }
  return out;
}

}  // namespace semtwin::mapping
