// find_homography against every OpenCV findHomography method on real image pairs with real
// detector matches: the 25 Oxford pairs img1 -> img2..img6 of graf, boat, bikes, leuven and ubc
// (tests/data/oxford, true homographies H1toNp), matched twice: by our SURF with the ratio test
// (semtwin::match_descriptors, ratio 0.8, mutual) and by OpenCV SIFT (4000 features, ratio 0.8).
// Every method gets the same matches and the same 3 px threshold in the same run.
// Held out from what the estimator was tuned on: --pairs all adds the 50 pairs imgI -> imgJ,
// 2 <= I < J (true H = H1toJ H1toI^-1), and --detectors names others: OpenCV's AKAZE and ORB
// (4000 features), binary descriptors matched by Hamming distance with the same ratio test.
//
// Error: the symmetric transfer error of an estimate H against the true Ht, over a 10 px grid:
// mean |H x - Ht x| over the image-1 points whose true image lies inside image N, and mean
// |H^-1 y - Ht^-1 y| over the image-N points whose true image lies inside image 1; their mean.
// A method "fails" on a pair when it returns no H or an error above 20 px (not the plane's
// homography). Pairs where every method fails are listed and left out of the summary; elsewhere
// a failure counts with its error (infinite without an H), so the worst case shows it.
// Time: this thread's CPU time per call, the minimum over 3 calls; OpenCV single-threaded.
//
// Usage: homography_real_pairs [--quiet] [--cache DIR] [--pairs first|all] [--detectors surf,sift,akaze,orb]
//                              [--shuffles K] [--frame-angle DEG] [--frame-scale K] [--sample-angle DEG]
//                              [--sample-scale K]
//   --shuffles K: each pair's matches in K orders (the first as detected), each a row of its own:
//   on pairs with few good matches the outcome is a draw, and one order shows only one draw.
//   semtwin+frames: find_homography with the features' frames (each match's scale ratio and
//   orientations); --frame-angle, --frame-scale, --sample-angle, --sample-scale set its tolerances
//   (by default RobustHomographyOptions').
//   --cache DIR: keep the matches in DIR (computed on the first run, read on later ones), so that
//   a change to the estimator is measured without detecting again. The files (DIR/<detector>_<seq>_
//   <I>to<J>_frames) hold each match's points, scale ratio and angles.
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <ctime>
#include <fstream>
#include <functional>
#include <map>
#include <random>
#include <memory>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "features/matcher.hpp"
#include "features/surf.hpp"
#include "geometry/grid_error.hpp"
#include "geometry/homography.hpp"
#include "geometry/oxford_pairs.hpp"
#include "geometry/robust_homography.hpp"
#include "image/gray_image.hpp"

using namespace semtwin::geometry;

namespace {

const std::string kData = std::string(SEMTWIN_TEST_DATA_DIR) + "/oxford/";
RobustHomographyOptions g_frame_options;  // semtwin+frames' tolerances (--frame-angle etc.)
constexpr double kThresholdPx = 3.0;
constexpr double kFailPx = 20.0;

double cpu_us() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec * 1e6 + t.tv_nsec * 1e-3;
}

// Each match's points and its features' frames: scale_ratio = dst feature's scale / src's, the
// angles in radians (as the detectors measure them, from +x towards +y).
struct Matches {
  Eigen::Matrix2Xd src, dst;
  Eigen::VectorXd scale_ratio, src_angle, dst_angle;
  void resize(Eigen::Index n) {
    src.resize(2, n), dst.resize(2, n), scale_ratio.resize(n), src_angle.resize(n), dst_angle.resize(n);
  }
  // Match i from two features' positions, scales and angles (degrees).
  void set(Eigen::Index i, double x1, double y1, double s1, double a1, double x2, double y2, double s2, double a2) {
    src.col(i) << x1, y1;
    dst.col(i) << x2, y2;
    scale_ratio(i) = s2 / s1;
    src_angle(i) = a1 * M_PI / 180, dst_angle(i) = a2 * M_PI / 180;
  }
};

using oxford_pairs::read_matrix3;

bool read_cached(const std::string& path, Matches* m) {
  std::ifstream f(path);
  long n = 0;
  if (!(f >> n) || n < 0) return false;
  m->resize(n);
  for (long i = 0; i < n; ++i)
    f >> m->src(0, i) >> m->src(1, i) >> m->dst(0, i) >> m->dst(1, i) >> m->scale_ratio(i) >> m->src_angle(i) >>
        m->dst_angle(i);
  return bool(f);
}

void write_cached(const std::string& path, const Matches& m) {
  std::ofstream f(path);
  f.precision(17);
  f << m.src.cols() << "\n";
  for (Eigen::Index i = 0; i < m.src.cols(); ++i)
    f << m.src(0, i) << " " << m.src(1, i) << " " << m.dst(0, i) << " " << m.dst(1, i) << " " << m.scale_ratio(i)
      << " " << m.src_angle(i) << " " << m.dst_angle(i) << "\n";
}

// One detector's features of the images of a sequence, matched img1 -> imgN.
class Detector {
 public:
  virtual ~Detector() = default;
  virtual const char* name() const = 0;
  virtual void describe(const std::string& path) = 0;  // appends the image's features
  virtual Matches match(int a, int b) const = 0;       // features of image a -> image b
  virtual void clear() = 0;
};

class OurSurf : public Detector {
 public:
  const char* name() const override { return "SURF"; }
  void describe(const std::string& path) override {
    features_.push_back(semtwin::detect_and_describe(semtwin::read_gray_image(path)));
  }
  Matches match(int a, int b) const override {
    semtwin::MatchOptions o;
    o.ratio = 0.8;
    const std::vector<semtwin::Match> m = semtwin::match_descriptors(features_[a], features_[b], o);
    Matches out;
    out.resize(Eigen::Index(m.size()));
    for (std::size_t i = 0; i < m.size(); ++i) {
      const auto& p = features_[a].features[m[i].query];
      const auto& q = features_[b].features[m[i].train];
      out.set(Eigen::Index(i), p.x, p.y, p.scale, p.angle, q.x, q.y, q.scale, q.angle);
    }
    return out;
  }
  void clear() override { features_.clear(); }

 private:
  std::vector<semtwin::SurfFeatures> features_;
};

// An OpenCV detector and descriptor, matched by brute force with the ratio test.
class OpenCvFeatures : public Detector {
 public:
  OpenCvFeatures(const char* name, cv::Ptr<cv::Feature2D> f, int norm) : name_(name), f_(std::move(f)), norm_(norm) {}
  const char* name() const override { return name_; }
  void describe(const std::string& path) override {
    std::vector<cv::KeyPoint> k;
    cv::Mat d;
    f_->detectAndCompute(cv::imread(path, cv::IMREAD_GRAYSCALE), cv::noArray(), k, d);
    keys_.push_back(k), descriptors_.push_back(d);
  }
  Matches match(int a, int b) const override {
    std::vector<std::vector<cv::DMatch>> knn;
    cv::BFMatcher(norm_).knnMatch(descriptors_[a], descriptors_[b], knn, 2);
    std::vector<std::pair<cv::KeyPoint, cv::KeyPoint>> kept;
    for (const auto& m : knn)
      if (m.size() == 2 && m[0].distance < 0.8 * m[1].distance)
        kept.push_back({keys_[a][m[0].queryIdx], keys_[b][m[0].trainIdx]});
    Matches out;
    out.resize(Eigen::Index(kept.size()));
    for (std::size_t i = 0; i < kept.size(); ++i) {
      const cv::KeyPoint &p = kept[i].first, &q = kept[i].second;
      out.set(Eigen::Index(i), p.pt.x, p.pt.y, p.size, p.angle, q.pt.x, q.pt.y, q.size, q.angle);
    }
    return out;
  }
  void clear() override { keys_.clear(), descriptors_.clear(); }

 private:
  const char* name_;
  cv::Ptr<cv::Feature2D> f_;
  int norm_;
  std::vector<std::vector<cv::KeyPoint>> keys_;
  std::vector<cv::Mat> descriptors_;
};

double symmetric_error(const Eigen::Matrix3d& H, const Eigen::Matrix3d& Ht, cv::Size s1, cv::Size sN) {
  return symmetric_grid_error(H, Ht, {s1.width, s1.height}, {sN.width, sN.height}, 10);
}

struct Method {
  std::string name;
  bool ours = false;
  std::function<Eigen::Matrix3d(const Matches&)> estimate;  // NaN matrix: no H
};

Eigen::Matrix3d cv_homography(const Matches& m, int method) {
  std::vector<cv::Point2d> a(m.src.cols()), b(m.src.cols());
  for (Eigen::Index i = 0; i < m.src.cols(); ++i) a[i] = {m.src(0, i), m.src(1, i)}, b[i] = {m.dst(0, i), m.dst(1, i)};
  const cv::Mat H = cv::findHomography(a, b, method, kThresholdPx, cv::noArray(), 2000, 0.999);
  Eigen::Matrix3d out = Eigen::Matrix3d::Constant(NAN);
  if (H.empty()) return out;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out(r, c) = H.at<double>(r, c);
  return out;
}

std::vector<Method> methods() {
  std::vector<Method> m;
  m.push_back({"semtwin", true, [](const Matches& x) {
                 RobustHomographyOptions o;
                 o.threshold_px = kThresholdPx;
                 const RobustHomography r = find_homography(x.src, x.dst, o);
                 return r.found ? r.H : Eigen::Matrix3d::Constant(NAN);
               }});
  // The same with the features' frames (scale ratio, orientations): match_frames.hpp.
  m.push_back({"semtwin+frames", true, [](const Matches& x) {
                 RobustHomographyOptions o = g_frame_options;
                 o.threshold_px = kThresholdPx;
                 const RobustHomography r =
                     find_homography(x.src, x.dst, MatchFrames{x.scale_ratio, x.src_angle, x.dst_angle}, o);
                 return r.found ? r.H : Eigen::Matrix3d::Constant(NAN);
               }});
  for (auto [name, flag] : std::vector<std::pair<const char*, int>>{{"RANSAC", cv::RANSAC},
                                                                     {"LMEDS", cv::LMEDS},
                                                                     {"RHO", cv::RHO},
                                                                     {"USAC_DEFAULT", cv::USAC_DEFAULT},
                                                                     {"USAC_ACCURATE", cv::USAC_ACCURATE},
                                                                     {"USAC_MAGSAC", cv::USAC_MAGSAC}})
    m.push_back({name, false, [flag = flag](const Matches& x) { return cv_homography(x, flag); }});
  return m;
}

struct Row {
  std::string pair;
  int matches = 0;
  std::vector<double> error, us;
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  if (v.empty()) return NAN;
  const std::size_t h = v.size() / 2;
  return v.size() % 2 ? v[h] : 0.5 * (v[h - 1] + v[h]);
}

void summarise(const char* detector, const char* what, const std::vector<Method>& ms, const std::vector<Row>& rows) {
  std::vector<const Row*> kept;
  std::printf("\n-- %s%s: summary over the pairs where some method succeeds (error <= %.0f px)\n", detector, what,
              kFailPx);
  std::printf("   left out (every method fails):");
  int left_out = 0;
  for (const Row& r : rows) {
    const bool any = std::any_of(r.error.begin(), r.error.end(), [](double e) { return e <= kFailPx; });
    if (any) kept.push_back(&r);
    else std::printf(" %s", r.pair.c_str()), ++left_out;
  }
  std::printf("%s\n", left_out ? "" : " none");
  struct Stat {
    double median, mean, worst, us_median;
    int failures;
    std::string worst_pair;
  };
  std::vector<Stat> st;
  for (std::size_t k = 0; k < ms.size(); ++k) {
    std::vector<double> e, t;
    Stat s{0, 0, 0, 0, 0, ""};
    for (const Row* r : kept) {
      e.push_back(r->error[k]), t.push_back(r->us[k]);
      s.failures += !(r->error[k] <= kFailPx);
      if (!(r->error[k] <= s.worst)) s.worst = r->error[k], s.worst_pair = r->pair;
    }
    s.median = median(e);
    double sum = 0;
    for (double x : e) sum += x;
    s.mean = sum / double(e.size());
    s.us_median = median(t);
    st.push_back(s);
  }
  // The best OpenCV method on each figure (lowest), to which ours is compared.
  auto best_cv = [&](auto field) {
    double b = INFINITY;
    for (std::size_t k = 0; k < st.size(); ++k)
      if (!ms[k].ours) b = std::min(b, field(st[k]));
    return b;
  };
  const double bm = best_cv([](const Stat& s) { return s.median; });
  const double bw = best_cv([](const Stat& s) { return s.worst; });
  const double ba = best_cv([](const Stat& s) { return s.mean; });
  std::printf("   %zu pairs   %-14s %9s %9s %9s %-13s %4s %12s\n", kept.size(), "method", "median", "mean", "worst",
              "(worst pair)", "fail", "median us");
  for (std::size_t k = 0; k < ms.size(); ++k)
    std::printf("            %-14s %9.3f %9.3f %9.3f %-13s %4d %12.0f\n", ms[k].name.c_str(), st[k].median, st[k].mean,
                st[k].worst, ("(" + st[k].worst_pair + ")").c_str(), st[k].failures, st[k].us_median);
  // Time against the OpenCV method with the best median error, pair by pair.
  std::size_t most_accurate = ms.size();
  for (std::size_t k = 0; k < st.size(); ++k)
    if (!ms[k].ours && (most_accurate == ms.size() || st[k].median < st[most_accurate].median)) most_accurate = k;
  for (std::size_t k = 0; k < ms.size(); ++k) {
    if (!ms[k].ours) continue;
    std::printf("   %s / best OpenCV: median %.3f, mean %.3f, worst %.3f\n", ms[k].name.c_str(), st[k].median / bm,
                st[k].mean / ba, st[k].worst / bw);
    std::vector<double> ratio;
    for (const Row* r : kept) ratio.push_back(r->us[k] / r->us[most_accurate]);
    std::printf("   time %s / %s (the most accurate OpenCV method by median): median ratio %.2f over the pairs\n",
                ms[k].name.c_str(), ms[most_accurate].name.c_str(), median(ratio));
  }
}


// The matches in the k-th order: as detected for k = 0, else a permutation drawn from seed k
// (every method sees the same orders; a robust estimator's draws depend on it).
Matches shuffled(const Matches& m, int k) {
  if (k == 0) return m;
  std::vector<Eigen::Index> order(m.src.cols());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = Eigen::Index(i);
  std::mt19937_64 rng{std::uint64_t(k)};
  std::shuffle(order.begin(), order.end(), rng);
  Matches out;
  out.resize(Eigen::Index(order.size()));
  for (std::size_t i = 0; i < order.size(); ++i) {
    const Eigen::Index j = order[i];
    out.src.col(i) = m.src.col(j), out.dst.col(i) = m.dst.col(j);
    out.scale_ratio(i) = m.scale_ratio(j), out.src_angle(i) = m.src_angle(j), out.dst_angle(i) = m.dst_angle(j);
  }
  return out;
}

// Every method on one pair's matches: its error against the true Ht and its time per call.
Row measure(const std::vector<Method>& ms, const Matches& m, const Eigen::Matrix3d& Ht, cv::Size si, cv::Size sj,
            const std::string& name) {
  Row row;
  row.pair = name;
  row.matches = int(m.src.cols());
  for (const Method& method : ms) {
    Eigen::Matrix3d H = Eigen::Matrix3d::Constant(NAN);
    double us = NAN;
    if (m.src.cols() >= 4) {
      double best = INFINITY;
      for (int rep = 0; rep < 3; ++rep) {
        const double t0 = cpu_us();
        H = method.estimate(m);
        best = std::min(best, cpu_us() - t0);
      }
      us = best;
    }
    row.error.push_back(symmetric_error(H, Ht, si, sj));
    row.us.push_back(us);
  }
  return row;
}

// Each pair's median over its `orders` consecutive rows, method by method: the typical outcome
// of a randomised estimator on that pair (one order is one draw).
std::vector<Row> pair_medians(const std::vector<Row>& rows, int orders) {
  std::vector<Row> out;
  for (std::size_t a = 0; a + orders <= rows.size(); a += orders) {
    Row r = rows[a];
    r.pair = r.pair.substr(0, r.pair.rfind(" #"));
    for (std::size_t k = 0; k < r.error.size(); ++k) {
      std::vector<double> e, t;
      for (int o = 0; o < orders; ++o) e.push_back(rows[a + o].error[k]), t.push_back(rows[a + o].us[k]);
      r.error[k] = median(e), r.us[k] = median(t);
    }
    out.push_back(r);
  }
  return out;
}

void print_row(const Row& row) {
  std::printf("%-12s %7d", row.pair.c_str(), row.matches);
  for (std::size_t k = 0; k < row.error.size(); ++k) {
    if (std::isfinite(row.error[k]) && row.error[k] < 1e4) std::printf(" %7.3f %6.0f", row.error[k], row.us[k]);
    else std::printf(" %7s %6.0f", "fail", row.us[k]);
  }
  std::printf("\n");
}

std::vector<std::string> split(const std::string& list) {
  std::vector<std::string> out;
  std::size_t a = 0;
  while (a <= list.size()) {
    const std::size_t b = std::min(list.find(',', a), list.size());
    if (b > a) out.push_back(list.substr(a, b - a));
    a = b + 1;
  }
  return out;
}

std::unique_ptr<Detector> make_detector(const std::string& name) {
  if (name == "surf") return std::make_unique<OurSurf>();
  if (name == "sift") return std::make_unique<OpenCvFeatures>("SIFT", cv::SIFT::create(4000), cv::NORM_L2);
  if (name == "akaze") return std::make_unique<OpenCvFeatures>("AKAZE", cv::AKAZE::create(), cv::NORM_HAMMING);
  if (name == "orb") return std::make_unique<OpenCvFeatures>("ORB", cv::ORB::create(4000), cv::NORM_HAMMING);
  return nullptr;
}

// The pairs (I, J) of a sequence: 1 -> 2..6, or with `all` every I < J.
std::vector<std::pair<int, int>> pairs_of(bool all) {
  std::vector<std::pair<int, int>> p;
  for (int i = 1; i <= (all ? 5 : 1); ++i)
    for (int j = i + 1; j <= 6; ++j) p.push_back({i, j});
  return p;
}

}  // namespace

int main(int argc, char** argv) {
  bool quiet = false, all_pairs = false;
  int shuffles = 1;
  std::string cache, detectors = "surf,sift";
  auto usage = [&] {
    std::fprintf(stderr, "usage: %s [--quiet] [--cache DIR] [--pairs first|all] [--detectors surf,sift,akaze,orb] [--shuffles K] "
                 "[--frame-angle DEG] [--frame-scale K] [--sample-angle DEG] [--sample-scale K]\n",
                 argv[0]);
    return 2;
  };
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--quiet") quiet = true;
    else if (a == "--cache" && i + 1 < argc) cache = argv[++i];
    else if (a == "--pairs" && i + 1 < argc) {
      const std::string v = argv[++i];
      if (v != "first" && v != "all") return usage();
      all_pairs = v == "all";
    } else if (a == "--detectors" && i + 1 < argc) detectors = argv[++i];
    else if (a == "--frame-angle" && i + 1 < argc) g_frame_options.frame_angle_tolerance_deg = std::atof(argv[++i]);
    else if (a == "--frame-scale" && i + 1 < argc) g_frame_options.frame_scale_tolerance = std::atof(argv[++i]);
    else if (a == "--sample-angle" && i + 1 < argc) g_frame_options.sample_angle_tolerance_deg = std::atof(argv[++i]);
    else if (a == "--sample-scale" && i + 1 < argc) g_frame_options.sample_scale_tolerance = std::atof(argv[++i]);
    else if (a == "--shuffles" && i + 1 < argc) {
      shuffles = std::atoi(argv[++i]);
      if (shuffles < 1) return usage();
    }
    else return usage();
  }
  std::vector<std::unique_ptr<Detector>> dets;
  for (const std::string& name : split(detectors)) {
    dets.push_back(make_detector(name));
    if (!dets.back()) return usage();
  }
  std::error_code made;  // a cache under a folder not made yet (out/ on a fresh clone) is made with it
  if (!cache.empty()) std::filesystem::create_directories(cache, made);
  if (made) std::fprintf(stderr, "--cache %s: %s (matches not kept)\n", cache.c_str(), made.message().c_str());
  cv::setNumThreads(1);
  const std::vector<Method> ms = methods();
  std::printf("== Oxford pairs %s, real matches, threshold %.0f px: symmetric transfer error against the true H "
              "(px) and CPU time per call (us)\n",
              all_pairs ? "I->J, I < J" : "1->N", kThresholdPx);
  for (const auto& det : dets) {
    std::vector<Row> rows;
    if (!quiet) {
      std::printf("\n-- %s matches\n%-12s %7s", det->name(), "pair", "matches");
      for (const Method& m : ms) std::printf(" %14s", m.name.c_str());
      std::printf("\n");
    }
    for (const char* seq : {"graf", "boat", "bikes", "leuven", "ubc"}) {
      const std::string dir = kData + seq;
      det->clear();
      bool described = false;
      for (const auto [i, j] : pairs_of(all_pairs)) {
        const std::string ij = std::to_string(i) + "to" + std::to_string(j);
        const cv::Mat imi = cv::imread(dir + "/img" + std::to_string(i) + ".png", cv::IMREAD_GRAYSCALE);
        const cv::Mat imj = cv::imread(dir + "/img" + std::to_string(j) + ".png", cv::IMREAD_GRAYSCALE);
        if (imi.empty() || imj.empty()) throw std::runtime_error("missing an image of " + dir);
        // I -> J through image 1: x_J = H1toJ H1toI^-1 x_I.
        Eigen::Matrix3d Ht = read_matrix3(dir + "/H1to" + std::to_string(j) + "p");
        if (i > 1) Ht = Ht * read_matrix3(dir + "/H1to" + std::to_string(i) + "p").inverse();
        Matches m;
        const std::string cached = cache.empty() ? "" : cache + "/" + det->name() + "_" + seq + "_" + ij + "_frames";
        if (cached.empty() || !read_cached(cached, &m)) {
          if (!described) {
            for (int k = 1; k <= 6; ++k) det->describe(dir + "/img" + std::to_string(k) + ".png");
            described = true;
          }
          m = det->match(i - 1, j - 1);
          if (!cached.empty()) write_cached(cached, m);
        }
        for (int k = 0; k < shuffles; ++k) {
          std::string name = std::string(seq) + " " + std::to_string(i) + "->" + std::to_string(j);
          if (shuffles > 1) name += " #" + std::to_string(k);
          rows.push_back(measure(ms, shuffled(m, k), Ht, imi.size(), imj.size(), name));
          if (!quiet) print_row(rows.back());
        }
      }
    }
    if (shuffles == 1) {
      summarise(det->name(), "", ms, rows);
    } else {
      summarise(det->name(), ", every order of the matches", ms, rows);
      summarise(det->name(), ", each pair's median over its orders", ms, pair_medians(rows, shuffles));
    }
  }
  return 0;
}
