#include "features/matcher.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <thread>

#include "core/error.hpp"
#include "core/parallel.hpp"

namespace semtwin {

namespace {

// Eight lanes; GCC lowers these to AVX2 in the avx2 clone and to pairs of SSE registers otherwise.
// The helpers passing them by value are internal to this file, so the ABI note GCC gives about
// 32-byte vectors without AVX does not concern any caller.
#pragma GCC diagnostic ignored "-Wpsabi"
typedef float v8f __attribute__((vector_size(32)));
typedef int v8i __attribute__((vector_size(32)));
constexpr int kLanes = 8;
constexpr int kQueries = 4;  // queries scanned together, sharing each load of train descriptors
constexpr float kInfinity = std::numeric_limits<float>::infinity();

// One Laplacian-sign group of train descriptors, transposed into blocks of 8: block t, dimension k
// holds that coordinate of trains 8t..8t+7. Padding lanes get an infinite norm, hence distance.
struct TrainBlocks {
  int dims = 0;
  int blocks = 0;
  std::vector<int> index;  // original row of each packed train
  std::vector<float> values;  // blocks x dims x 8
  std::vector<float> norms;   // blocks x 8
};

// Plain float storage read and written through memcpy: no alignment promises needed.
inline v8f load(const float* p) {
  v8f v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline v8i load(const int* p) {
  v8i v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline void store(float* p, v8f v) { std::memcpy(p, &v, sizeof v); }
inline void store(int* p, v8i v) { std::memcpy(p, &v, sizeof v); }

TrainBlocks pack(const Descriptors& d, const std::vector<int>& rows) {
  TrainBlocks t;
  t.dims = static_cast<int>(d.cols());
  t.blocks = (static_cast<int>(rows.size()) + kLanes - 1) / kLanes;
  t.index = rows;
  t.values.assign(static_cast<std::size_t>(t.blocks) * t.dims * kLanes, 0.0f);
  t.norms.assign(static_cast<std::size_t>(t.blocks) * kLanes, kInfinity);
  for (std::size_t r = 0; r < rows.size(); ++r) {
    const int block = static_cast<int>(r / kLanes), lane = static_cast<int>(r % kLanes);
    float norm = 0;
    for (int k = 0; k < t.dims; ++k) {
      const float v = d(rows[r], k);
      t.values[(static_cast<std::size_t>(block) * t.dims + k) * kLanes + lane] = v;
      norm += v * v;
    }
    t.norms[r] = norm;
  }
  return t;
}

// Per query, per lane: nearest and second-nearest distances and the nearest's packed index.
struct LaneBest {
  v8f best1, best2;
  v8i index1;
};

// Scans all train blocks for kQueries queries (row-major, t.dims each) with squared norms
// `query_norms` (infinite for padding). Updates each query's lanes and the running nearest query
// (distance, packed query number) of every train lane.
__attribute__((target_clones("avx2", "default"))) void scan(const TrainBlocks& t, const float* queries,
                                                            const float* query_norms, int first_query,
                                                            LaneBest* best, float* column_best,
                                                            int* column_index) {
  const int dims = t.dims;
  const float* q0 = queries;
  const float* q1 = q0 + dims;
  const float* q2 = q1 + dims;
  const float* q3 = q2 + dims;
  v8i lane_index;
  for (int l = 0; l < kLanes; ++l) lane_index[l] = l;
  for (int b = 0; b < t.blocks; ++b) {
    const float* values = &t.values[static_cast<std::size_t>(b) * dims * kLanes];
    v8f a0{}, a1{}, a2{}, a3{};
    for (int k = 0; k < dims; ++k) {
      const v8f v = load(values + k * kLanes);
      a0 += q0[k] * v;
      a1 += q1[k] * v;
      a2 += q2[k] * v;
      a3 += q3[k] * v;
    }
    const v8f norms = load(&t.norms[b * kLanes]);
    const v8f d[kQueries] = {query_norms[0] + norms - 2.0f * a0, query_norms[1] + norms - 2.0f * a1,
                             query_norms[2] + norms - 2.0f * a2, query_norms[3] + norms - 2.0f * a3};
    const v8i train = lane_index + b * kLanes;
    v8f nearest = d[0];
    v8i nearest_query = v8i{} + first_query;
    for (int q = 0; q < kQueries; ++q) {
      LaneBest& r = best[q];
      const v8i closer = d[q] < r.best1;
      r.best2 = closer ? r.best1 : (d[q] < r.best2 ? d[q] : r.best2);
      r.best1 = closer ? d[q] : r.best1;
      r.index1 = closer ? train : r.index1;
      if (q > 0) {
        const v8i better = d[q] < nearest;
        nearest = better ? d[q] : nearest;
        nearest_query = better ? v8i{} + (first_query + q) : nearest_query;
      }
    }
    const v8f column = load(column_best + b * kLanes);
    const v8i better = nearest < column;
    store(column_best + b * kLanes, better ? nearest : column);
    store(column_index + b * kLanes, better ? nearest_query : load(column_index + b * kLanes));
  }
}

struct Nearest {
  float d1 = kInfinity, d2 = kInfinity;
  int train = -1;  // packed index
};

// Nearest over the lanes, ties to the lower index, and the second nearest over everything else.
Nearest reduce(const LaneBest& r) {
  Nearest n;
  int lane = -1;
  for (int l = 0; l < kLanes; ++l) {
    if (lane < 0 || r.best1[l] < n.d1 || (r.best1[l] == n.d1 && r.index1[l] < n.train)) {
      n.d1 = r.best1[l];
      n.train = r.index1[l];
      lane = l;
    }
  }
  for (int l = 0; l < kLanes; ++l) n.d2 = std::min(n.d2, l == lane ? r.best2[l] : r.best1[l]);
  return n;
}

float ssd(const Descriptors& a, int i, const Descriptors& b, int j) {
  double sum = 0;
  for (int k = 0; k < a.cols(); ++k) {
    const double d = static_cast<double>(a(i, k)) - b(j, k);
    sum += d * d;
  }
  return static_cast<float>(sum);
}

void check_signs(const std::vector<int>& signs, const Descriptors& d, const char* which) {
  if (!signs.empty() && signs.size() != static_cast<std::size_t>(d.rows())) {
    throw InvalidInput(std::string(which) + " has " + std::to_string(signs.size()) + " Laplacian signs for " +
                       std::to_string(d.rows()) + " descriptors");
  }
}

}  // namespace

std::vector<Match> match_descriptors(const Descriptors& query, const Descriptors& train,
                                     const std::vector<int>& query_signs, const std::vector<int>& train_signs,
                                     const MatchOptions& options) {
  if (query.rows() > 0 && train.rows() > 0 && query.cols() != train.cols()) {
    throw InvalidInput("cannot match descriptors of length " + std::to_string(query.cols()) + " with length " +
                       std::to_string(train.cols()));
  }
  if (!(options.ratio > 0.0 && options.ratio <= 1.0)) throw InvalidInput("ratio must lie in (0, 1]");
  if (options.threads < 0) throw InvalidInput("threads must be >= 0 (0: every core)");
  if (!query.allFinite() || !train.allFinite()) throw InvalidInput("descriptors must be finite (no NaN)");
  check_signs(query_signs, query, "the query set");
  check_signs(train_signs, train, "the train set");
  const bool by_sign = !query_signs.empty() && !train_signs.empty();

  std::vector<Match> matches;
  if (query.rows() == 0 || train.rows() == 0) return matches;
  const int dims = static_cast<int>(query.cols());
  const double ratio2 = options.ratio * options.ratio;

  for (int sign : {1, -1}) {
    std::vector<int> q_rows, t_rows;
    for (int i = 0; i < query.rows(); ++i)
      if (!by_sign || (query_signs[i] >= 0 ? 1 : -1) == sign) q_rows.push_back(i);
    for (int j = 0; j < train.rows(); ++j)
      if (!by_sign || (train_signs[j] >= 0 ? 1 : -1) == sign) t_rows.push_back(j);
    if (!by_sign && sign < 0) break;
    if (q_rows.empty() || t_rows.empty()) continue;

    const TrainBlocks t = pack(train, t_rows);
    const int groups = (static_cast<int>(q_rows.size()) + kQueries - 1) / kQueries;
    // Queries copied contiguous, padded to whole groups with zero vectors of infinite norm.
    std::vector<float> q_values(static_cast<std::size_t>(groups) * kQueries * dims, 0.0f);
    std::vector<float> q_norms(static_cast<std::size_t>(groups) * kQueries, kInfinity);
    for (std::size_t r = 0; r < q_rows.size(); ++r) {
      float norm = 0;
      for (int k = 0; k < dims; ++k) {
        const float v = query(q_rows[r], k);
        q_values[r * dims + k] = v;
        norm += v * v;
      }
      q_norms[r] = norm;
    }

    std::vector<Nearest> nearest(q_rows.size());
    // Each thread keeps its own column minima; merged below in query order, so ties resolve the same
    // way (to the lower query) whatever the thread count.
    int threads = options.threads <= 0 ? static_cast<int>(std::max(1u, std::thread::hardware_concurrency()))
                                       : options.threads;
    threads = std::max(1, std::min(threads, groups));
    const std::size_t columns = static_cast<std::size_t>(t.blocks) * kLanes;
    std::vector<std::vector<float>> column_best(threads, std::vector<float>(columns, kInfinity));
    std::vector<std::vector<int>> column_index(threads, std::vector<int>(columns, -1));
    auto work = [&](int thread, int begin, int end) {
      for (int g = begin; g < end; ++g) {
        LaneBest best[kQueries];
        for (auto& b : best) b = {v8f{} + kInfinity, v8f{} + kInfinity, v8i{} - 1};
        scan(t, &q_values[static_cast<std::size_t>(g) * kQueries * dims], &q_norms[g * kQueries], g * kQueries,
             best, column_best[thread].data(), column_index[thread].data());
        for (int q = 0; q < kQueries; ++q) {
          const int r = g * kQueries + q;
          if (r < static_cast<int>(q_rows.size())) nearest[r] = reduce(best[q]);
        }
      }
    };
    if (threads == 1) {
      work(0, 0, groups);
    } else {
      std::vector<std::thread> pool;
      for (int th = 0; th < threads; ++th) {
        pool.emplace_back(work, th, static_cast<int>(static_cast<long long>(groups) * th / threads),
                          static_cast<int>(static_cast<long long>(groups) * (th + 1) / threads));
      }
      for (auto& p : pool) p.join();
    }
    // Column minima: thread ranges are in increasing query order, so a strict < keeps the lower one.
    std::vector<int> train_nearest(t_rows.size(), -1);
    std::vector<float> train_distance(t_rows.size(), kInfinity);
    for (int th = 0; th < threads; ++th) {
      for (std::size_t j = 0; j < t_rows.size(); ++j) {
        const float d = column_best[th][j];
        if (d < train_distance[j]) {
          train_distance[j] = d;
          train_nearest[j] = column_index[th][j];
        }
      }
    }

    for (std::size_t r = 0; r < q_rows.size(); ++r) {
      const Nearest& n = nearest[r];
      if (n.train < 0) continue;
      const float d1 = std::max(0.0f, n.d1), d2 = std::max(0.0f, n.d2);
      if (std::isfinite(d2) && !(d1 < ratio2 * d2) && options.ratio < 1.0) continue;
      if (options.mutual && train_nearest[n.train] != static_cast<int>(r)) continue;
      const int i = q_rows[r], j = t.index[n.train];
      matches.push_back({i, j, ssd(query, i, train, j)});
    }
  }
  std::sort(matches.begin(), matches.end(), [](const Match& a, const Match& b) { return a.query < b.query; });
  return matches;
}

std::vector<Match> match_descriptors(const SurfFeatures& query, const SurfFeatures& train,
                                     const MatchOptions& options) {
  std::vector<int> qs, ts;
  for (const Feature& f : query.features) qs.push_back(f.laplacian);
  for (const Feature& f : train.features) ts.push_back(f.laplacian);
  return match_descriptors(query.descriptors, train.descriptors, qs, ts, options);
}

}  // namespace semtwin
