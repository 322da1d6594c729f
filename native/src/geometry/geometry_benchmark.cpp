// The geometry figures of docs/geometry.md, ours beside OpenCV's (and ViSP's when built with it),
// all from the same run on the same data:
//   pose        the paper's accuracy sweep (10 mm marker at ~100 mm, f = 1024 px, 604 x 576,
//               36 points, tilt up to 45 deg, any spin, sigma 0.1 / 0.5 / 1 px, 500 poses);
//   homography  500 matches, 50 % outliers, sigma = 1 px on dst, 50 scenes;
//   oxford      the Oxford pairs 1->2..6 with OpenCV SIFT matches (our SURF is written elsewhere);
//   seeds       find_homography over 100 seeds on graf 1->3, graf 1->2, bikes 1->3;
//   handeye     ViSP's real eye-in-hand chessboard images against the Franka's kinematics.
// Usage: geometry_benchmark [pose] [homography] [oxford] [seeds] [handeye]   (no argument: all)
// Times are this thread's CPU time, the minimum over repeated passes of the whole data set, per
// call; OpenCV runs single-threaded (cv::setNumThreads(1)) like ours.
#include <Eigen/Dense>
#include <algorithm>
#include <ctime>
#include <cstdio>
#include <fstream>
#include <functional>
#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "geometry/estimate_pose.hpp"
#include "geometry/grid_error.hpp"
#include "geometry/homography.hpp"
#include "geometry/oxford_pairs.hpp"
#include "geometry/robust_homography.hpp"
#include "geometry/synthetic_scene.hpp"
#ifdef SEMTWIN_HAVE_VISP
#include "geometry/visp_peer.hpp"
#endif

using namespace semtwin::geometry;
namespace gt = semtwin::geometry::testing;

namespace {

const std::string kData = std::string(SEMTWIN_TEST_DATA_DIR);

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}
double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? NAN : s / v.size();
}

// This thread's CPU time in microseconds: the machine is shared, and wall time would count the
// other jobs' turns on the cores.
double cpu_us() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec * 1e6 + t.tv_nsec * 1e-3;
}

// Minimum over `repeats` passes of the CPU time of one pass, divided by calls per pass (microseconds).
double time_per_call_us(int calls, int repeats, const std::function<void()>& pass) {
  double best = 1e300;
  for (int r = 0; r < repeats; ++r) {
    const double t0 = cpu_us();
    pass();
    best = std::min(best, cpu_us() - t0);
  }
  return best / calls;
}

cv::Mat to_cv_points3(const Eigen::Matrix3Xd& X) {
  cv::Mat m(int(X.cols()), 1, CV_64FC3);
  for (int i = 0; i < X.cols(); ++i) m.at<cv::Vec3d>(i) = cv::Vec3d(X(0, i), X(1, i), X(2, i));
  return m;
}
cv::Mat to_cv_points2(const Eigen::Matrix2Xd& x) {
  cv::Mat m(int(x.cols()), 1, CV_64FC2);
  for (int i = 0; i < x.cols(); ++i) m.at<cv::Vec2d>(i) = cv::Vec2d(x(0, i), x(1, i));
  return m;
}
Pose from_cv(const cv::Mat& rvec, const cv::Mat& tvec) {
  cv::Mat R;
  cv::Rodrigues(rvec, R);
  Pose p;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) p.R(r, c) = R.at<double>(r, c);
    p.t(r) = tvec.at<double>(r);
  }
  return p;
}
cv::Mat cv_K(const Camera& c) { return (cv::Mat_<double>(3, 3) << c.fx, c.skew, c.cx, 0, c.fy, c.cy, 0, 0, 1); }

// ---------------------------------------------------------------------------------------------
// Pose sweep

struct Method {
  std::string name;
  std::function<bool(int k, Pose*)> solve;  // pose k of the current data set
};

void pose_sweep() {
  std::printf("\n== Pose sweep: 10 mm marker, 36 points, ~100 mm, f = 1024 px, 604x576, tilt <= 45 deg, 500 poses ==\n");
  std::printf("median rotation error / median translation error / flipped branch / time per call\n");
  const Camera cam = gt::paper_camera();
  const Eigen::Matrix3Xd X = gt::marker_grid();
  const cv::Mat K = cv_K(cam), cvX = to_cv_points3(X);
  const int n_poses = 500;
  for (double sigma : {0.1, 0.5, 1.0}) {
    std::mt19937_64 rng(1000 + int(sigma * 10));
    std::vector<Pose> truth(n_poses);
    std::vector<Eigen::Matrix2Xd> images(n_poses), normalised(n_poses);
    std::vector<cv::Mat> cv_images(n_poses);
    for (int k = 0; k < n_poses; ++k) {
      truth[k] = gt::random_paper_pose(rng);
      images[k] = gt::add_noise(gt::project(cam, truth[k], X), sigma, rng);
      cv_images[k] = to_cv_points2(images[k]);
      normalised[k].resize(2, X.cols());
      for (int i = 0; i < X.cols(); ++i) normalised[k].col(i) = cam.normalised(images[k].col(i));
    }
    EstimatePoseOptions full, posit_only, paper_rule;
    posit_only.refine = false;
    posit_only.posit = {100, 1e-10};
    paper_rule.posit.branch_choice = BranchChoice::by_error;
    std::vector<Method> methods = {
        {"semtwin estimate_pose", [&](int k, Pose* p) {
           const PoseEstimate e = estimate_pose(X, images[k], cam, full);
           *p = e.pose;
           return e.status == PoseStatus::ok;
         }},
        {"semtwin estimate_pose, paper's branch rule", [&](int k, Pose* p) {
           const PoseEstimate e = estimate_pose(X, images[k], cam, paper_rule);
           *p = e.pose;
           return e.status == PoseStatus::ok;
         }},
        {"semtwin coplanar POSIT only", [&](int k, Pose* p) {
           const PoseEstimate e = estimate_pose(X, images[k], cam, posit_only);
           *p = e.pose;
           return e.status == PoseStatus::ok || e.status == PoseStatus::not_converged;
         }},
        {"LM optimum (refine_pose from the truth)", [&](int k, Pose* p) {
           *p = refine_pose(X, images[k], cam, truth[k]).pose;
           return true;
         }},
        {"OpenCV solvePnP IPPE", [&](int k, Pose* p) {
           cv::Mat r, t;
           const bool ok = cv::solvePnP(cvX, cv_images[k], K, cv::noArray(), r, t, false, cv::SOLVEPNP_IPPE);
           if (ok) *p = from_cv(r, t);
           return ok;
         }},
        {"OpenCV solvePnP ITERATIVE", [&](int k, Pose* p) {
           cv::Mat r, t;
           const bool ok = cv::solvePnP(cvX, cv_images[k], K, cv::noArray(), r, t, false, cv::SOLVEPNP_ITERATIVE);
           if (ok) *p = from_cv(r, t);
           return ok;
         }},
#ifdef SEMTWIN_HAVE_VISP
        {"ViSP vpPose DEMENTHON", [&](int k, Pose* p) {
           return semtwin::bench::visp_pose(X, normalised[k], false, &p->R, &p->t);
         }},
        {"ViSP vpPose DEMENTHON_VIRTUAL_VS", [&](int k, Pose* p) {
           return semtwin::bench::visp_pose(X, normalised[k], true, &p->R, &p->t);
         }},
#endif
    };
    std::printf("\nsigma = %.1f px\n", sigma);
    for (const Method& m : methods) {
      std::vector<double> rot, trans;
      int flips = 0, failures = 0;
      for (int k = 0; k < n_poses; ++k) {
        Pose p;
        if (!m.solve(k, &p)) {
          ++failures;
          continue;
        }
        rot.push_back(rotation_angle_deg(p.R, truth[k].R));
        trans.push_back((p.t - truth[k].t).norm() * 1000);  // um
        flips += gt::flipped(truth[k], p);
      }
      const bool timed = m.name.rfind("LM optimum", 0) != 0;
      const double us = timed ? time_per_call_us(n_poses, 5, [&]() {
        Pose p;
        for (int k = 0; k < n_poses; ++k) m.solve(k, &p);
      })
                              : NAN;
      std::printf("  %-44s %7.3f deg / %6.1f um / flips %5.1f %% / failures %3d / %7.1f us\n", m.name.c_str(),
                  median(rot), median(trans), 100.0 * flips / n_poses, failures, us);
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Homography, synthetic

struct HomographyScene {
  Eigen::Matrix2Xd src, dst;
  std::vector<bool> inlier;
  Eigen::Matrix3d H;
};

HomographyScene homography_scene(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> ux(0, 603), uy(0, 575), u01(0, 1), a(-0.3, 0.3), s(0.8, 1.2), p(-3e-4, 3e-4);
  std::normal_distribution<double> g(0, 1.0);
  HomographyScene sc;
  const double c = std::cos(a(rng)), sn = std::sin(a(rng)), sc_ = s(rng);
  Eigen::Matrix3d A;
  A << sc_ * c, -sc_ * sn, 0, sc_ * sn, sc_ * c, 0, p(rng), p(rng), 1;
  Eigen::Matrix3d T1, T2;
  T1 << 1, 0, -301, 0, 1, -287, 0, 0, 1;
  T2 << 1, 0, 301 + 20 * a(rng), 0, 1, 287 + 20 * a(rng), 0, 0, 1;
  sc.H = normalise_homography(T2 * A * T1);
  const int n = 500;
  sc.src.resize(2, n);
  sc.dst.resize(2, n);
  sc.inlier.resize(n);
  for (int i = 0; i < n; ++i) {
    sc.src.col(i) << ux(rng), uy(rng);
    sc.inlier[i] = i % 2 == 0;  // exactly 50 % outliers
    if (sc.inlier[i]) sc.dst.col(i) = apply_homography(sc.H, sc.src.col(i)) + Eigen::Vector2d(g(rng), g(rng));
    else sc.dst.col(i) << ux(rng), uy(rng);
  }
  return sc;
}

double error_vs_truth(const HomographyScene& sc, const Eigen::Matrix3d& H) {
  double sum = 0;
  int n = 0;
  for (Eigen::Index i = 0; i < sc.src.cols(); ++i) {
    if (!sc.inlier[i]) continue;
    sum += (apply_homography(H, sc.src.col(i)) - apply_homography(sc.H, sc.src.col(i))).norm();
    ++n;
  }
  return sum / n;
}

cv::Mat cv_points(const Eigen::Matrix2Xd& x) {
  cv::Mat m(int(x.cols()), 1, CV_64FC2);
  for (int i = 0; i < x.cols(); ++i) m.at<cv::Vec2d>(i) = cv::Vec2d(x(0, i), x(1, i));
  return m;
}
Eigen::Matrix3d from_cv_H(const cv::Mat& H) {
  Eigen::Matrix3d E = Eigen::Matrix3d::Constant(NAN);
  if (H.empty()) return E;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) E(r, c) = H.at<double>(r, c);
  return E;
}

void homography_synthetic() {
  std::printf("\n== Homography: 500 matches, 50 %% outliers, sigma = 1 px on dst, threshold 3 px, 50 scenes ==\n");
  std::printf("mean over scenes of the mean transfer error of the true inliers against the true H / time per call\n");
  std::mt19937_64 rng(77);
  const int n_scenes = 50;
  std::vector<HomographyScene> scenes;
  std::vector<cv::Mat> cs, cd;
  for (int k = 0; k < n_scenes; ++k) {
    scenes.push_back(homography_scene(rng));
    cs.push_back(cv_points(scenes.back().src));
    cd.push_back(cv_points(scenes.back().dst));
  }
  struct HMethod {
    std::string name;
    std::function<Eigen::Matrix3d(int)> solve;
  };
  std::vector<HMethod> methods = {
      {"semtwin find_homography (LO-RANSAC + LM)", [&](int k) {
         const RobustHomography r = find_homography(scenes[k].src, scenes[k].dst);
         return r.found ? r.H : Eigen::Matrix3d::Constant(NAN);
       }},
      {"semtwin homography_dlt on the true inliers", [&](int k) {
         std::vector<int> in;
         for (int i = 0; i < 500; ++i)
           if (scenes[k].inlier[i]) in.push_back(i);
         Eigen::Matrix2Xd s(2, in.size()), d(2, in.size());
         for (std::size_t i = 0; i < in.size(); ++i) s.col(i) = scenes[k].src.col(in[i]), d.col(i) = scenes[k].dst.col(in[i]);
         return homography_dlt(s, d);
       }},
      {"OpenCV findHomography RANSAC", [&](int k) { return from_cv_H(cv::findHomography(cs[k], cd[k], cv::RANSAC, 3.0)); }},
      {"OpenCV findHomography USAC_DEFAULT", [&](int k) {
         return from_cv_H(cv::findHomography(cs[k], cd[k], cv::USAC_DEFAULT, 3.0));
       }},
      {"OpenCV findHomography RHO", [&](int k) { return from_cv_H(cv::findHomography(cs[k], cd[k], cv::RHO, 3.0)); }},
#ifdef SEMTWIN_HAVE_VISP
      {"ViSP vpHomography::ransac", [&](int k) {
         Eigen::Matrix3d H;
         return semtwin::bench::visp_homography(scenes[k].src, scenes[k].dst, 1, 3.0, &H) ? H
                                                                                           : Eigen::Matrix3d::Constant(NAN);
       }},
      {"ViSP vpHomography::robust", [&](int k) {
         Eigen::Matrix3d H;
         return semtwin::bench::visp_homography(scenes[k].src, scenes[k].dst, 2, 3.0, &H) ? H
                                                                                           : Eigen::Matrix3d::Constant(NAN);
       }},
#endif
  };
  for (const HMethod& m : methods) {
    std::vector<double> err;
    int failures = 0;
    for (int k = 0; k < n_scenes; ++k) {
      const Eigen::Matrix3d H = m.solve(k);
      const double e = H.allFinite() ? error_vs_truth(scenes[k], H) : NAN;
      if (!std::isfinite(e)) ++failures;
      else err.push_back(e);
    }
    const double us = time_per_call_us(n_scenes, 3, [&]() {
      for (int k = 0; k < n_scenes; ++k) m.solve(k);
    });
    std::printf("  %-44s mean %7.3f px / median %7.3f px / max %8.3f px / failures %2d / %8.1f us\n", m.name.c_str(),
                mean(err), median(err), err.empty() ? NAN : *std::max_element(err.begin(), err.end()), failures, us);
  }
}

// ---------------------------------------------------------------------------------------------
// Oxford pairs with SIFT matches

using oxford_pairs::read_matrix3;

// Mean |H x - H_true x| over a 20 px grid of image 1 whose true images fall inside image N.
double grid_error(const Eigen::Matrix3d& H, const Eigen::Matrix3d& Ht, cv::Size s1, cv::Size sN) {
  return grid_transfer_error(H, Ht, {s1.width, s1.height}, {sN.width, sN.height}, 20);
}

void oxford() {
  std::printf("\n== Oxford pairs 1->N, OpenCV SIFT matches (ratio 0.8), threshold 3 px ==\n");
  std::printf("mean |H x - H_true x| over image 1 (grid, points mapped inside image N); inliers / matches\n");
  cv::Ptr<cv::SIFT> sift = cv::SIFT::create(4000);
  cv::BFMatcher matcher(cv::NORM_L2);
  for (const char* seq : {"graf", "boat", "bikes", "leuven", "ubc"}) {
    const std::string dir = kData + "/oxford/" + seq;
    const cv::Mat im1 = cv::imread(dir + "/img1.png", cv::IMREAD_GRAYSCALE);
    if (im1.empty()) {
      std::printf("  %s: missing\n", seq);
      continue;
    }
    std::vector<cv::KeyPoint> k1;
    cv::Mat d1;
    sift->detectAndCompute(im1, cv::noArray(), k1, d1);
    for (int j = 2; j <= 6; ++j) {
      const cv::Mat imj = cv::imread(dir + "/img" + std::to_string(j) + ".png", cv::IMREAD_GRAYSCALE);
      const Eigen::Matrix3d Ht = read_matrix3(dir + "/H1to" + std::to_string(j) + "p");
      std::vector<cv::KeyPoint> kj;
      cv::Mat dj;
      sift->detectAndCompute(imj, cv::noArray(), kj, dj);
      std::vector<std::vector<cv::DMatch>> knn;
      matcher.knnMatch(d1, dj, knn, 2);
      std::vector<cv::Point2d> a, b;
      for (const auto& m : knn)
        if (m.size() == 2 && m[0].distance < 0.8 * m[1].distance) {
          a.push_back(k1[m[0].queryIdx].pt);
          b.push_back(kj[m[0].trainIdx].pt);
        }
      Eigen::Matrix2Xd src(2, a.size()), dst(2, a.size());
      for (std::size_t i = 0; i < a.size(); ++i) src.col(i) << a[i].x, a[i].y, dst.col(i) << b[i].x, b[i].y;
      std::printf("  %-6s 1->%d %5zu matches:", seq, j, a.size());
      if (a.size() < 4) {
        std::printf(" too few\n");
        continue;
      }
      const RobustHomography ours = find_homography(src, dst);
      double us_ours = time_per_call_us(1, 3, [&]() { find_homography(src, dst); });
      std::printf("  semtwin %8.3f px (%4d in, %6.0f us)", ours.found ? grid_error(ours.H, Ht, im1.size(), imj.size()) : NAN,
                  ours.num_inliers, us_ours);
      for (auto [name, flag] : {std::pair<const char*, int>{"USAC_DEFAULT", cv::USAC_DEFAULT}, {"RANSAC", cv::RANSAC}}) {
        cv::Mat mask;
        const cv::Mat H = cv::findHomography(a, b, flag, 3.0, mask);
        const double us = time_per_call_us(1, 3, [&]() { cv::findHomography(a, b, flag, 3.0); });
        std::printf("  %s %8.3f px (%4d in, %6.0f us)", name,
                    H.empty() ? NAN : grid_error(from_cv_H(H), Ht, im1.size(), imj.size()),
                    mask.empty() ? 0 : cv::countNonZero(mask), us);
      }
      std::printf("\n");
    }
  }
}

// How often the search ends in the wrong basin: find_homography over 100 seeds on the pairs the
// unit test checks with 5 (graf 1->3 holds a second, nearby group of matches).
void oxford_seeds() {
  std::printf("\n== Oxford pairs over 100 seeds (find_homography only; OpenCV's USAC takes no seed) ==\n");
  cv::Ptr<cv::SIFT> sift = cv::SIFT::create(4000);
  cv::BFMatcher matcher(cv::NORM_L2);
  for (auto [seq, j] : {std::pair<const char*, int>{"graf", 3}, {"graf", 2}, {"bikes", 3}}) {
    const std::string dir = kData + "/oxford/" + seq;
    const cv::Mat im1 = cv::imread(dir + "/img1.png", cv::IMREAD_GRAYSCALE);
    const cv::Mat imj = cv::imread(dir + "/img" + std::to_string(j) + ".png", cv::IMREAD_GRAYSCALE);
    if (im1.empty() || imj.empty()) {
      std::printf("  %s: missing\n", seq);
      continue;
    }
    const Eigen::Matrix3d Ht = read_matrix3(dir + "/H1to" + std::to_string(j) + "p");
    std::vector<cv::KeyPoint> k1, kj;
    cv::Mat d1, dj;
    sift->detectAndCompute(im1, cv::noArray(), k1, d1);
    sift->detectAndCompute(imj, cv::noArray(), kj, dj);
    std::vector<std::vector<cv::DMatch>> knn;
    matcher.knnMatch(d1, dj, knn, 2);
    std::vector<std::pair<cv::Point2d, cv::Point2d>> m;
    for (const auto& k : knn)
      if (k.size() == 2 && k[0].distance < 0.8 * k[1].distance) m.push_back({k1[k[0].queryIdx].pt, kj[k[0].trainIdx].pt});
    Eigen::Matrix2Xd src(2, m.size()), dst(2, m.size());
    for (std::size_t i = 0; i < m.size(); ++i) src.col(i) << m[i].first.x, m[i].first.y, dst.col(i) << m[i].second.x, m[i].second.y;
    std::vector<double> err;
    int above = 0;
    double us = 0;
    for (int seed = 1; seed <= 100; ++seed) {
      RobustHomographyOptions o;
      o.seed = std::uint64_t(seed);
      RobustHomography r;
      us += time_per_call_us(1, 1, [&]() { r = find_homography(src, dst, o); });
      const double e = r.found ? grid_error(r.H, Ht, im1.size(), imj.size()) : NAN;
      err.push_back(e);
      above += !(e <= 0.6);
    }
    std::printf("  %-6s 1->%d %5zu matches: grid error median %.3f px, max %.3f px, %3d of 100 seeds above 0.6 px, %6.0f us\n",
                seq, j, m.size(), median(err), *std::max_element(err.begin(), err.end()), above, us / 100);
  }
}

// ---------------------------------------------------------------------------------------------
// Hand-eye consistency on real images

Pose read_franka_pose(const std::string& path) {
  std::ifstream f(path);
  std::string line;
  std::vector<double> v;
  while (std::getline(f, line)) {
    const auto p = line.find('[');
    if (p != std::string::npos) v.push_back(std::stod(line.substr(p + 1)));
  }
  if (v.size() != 6) throw std::runtime_error("cannot read " + path);
  Pose pose;
  pose.t = Eigen::Vector3d(v[0], v[1], v[2]) * 1000;  // m -> mm
  pose.R = rotation_from_vector({v[3], v[4], v[5]});
  return pose;
}

struct HandEyeResult {
  double rot_deg = NAN, trans_mm = NAN;
  int images = 0;
};

// base_from_board_i = base_from_ee_i * ee_from_camera * camera_from_board_i must be the same for
// every image; ee_from_camera by cv::calibrateHandEye (Park). Mean deviation from the mean.
HandEyeResult hand_eye(const std::vector<Pose>& base_from_ee, const std::vector<Pose>& camera_from_board) {
  std::vector<cv::Mat> Rg, tg, Rc, tc;
  for (std::size_t i = 0; i < base_from_ee.size(); ++i) {
    cv::Mat R1(3, 3, CV_64F), t1(3, 1, CV_64F), R2(3, 3, CV_64F), t2(3, 1, CV_64F);
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) R1.at<double>(r, c) = base_from_ee[i].R(r, c), R2.at<double>(r, c) = camera_from_board[i].R(r, c);
      t1.at<double>(r) = base_from_ee[i].t(r);
      t2.at<double>(r) = camera_from_board[i].t(r);
    }
    Rg.push_back(R1), tg.push_back(t1), Rc.push_back(R2), tc.push_back(t2);
  }
  cv::Mat R, t;
  cv::calibrateHandEye(Rg, tg, Rc, tc, R, t, cv::CALIB_HAND_EYE_PARK);
  Pose ee_from_camera;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) ee_from_camera.R(r, c) = R.at<double>(r, c);
    ee_from_camera.t(r) = t.at<double>(r);
  }
  std::vector<Pose> base_from_board;
  Eigen::Matrix3d Rsum = Eigen::Matrix3d::Zero();
  Eigen::Vector3d tsum = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < base_from_ee.size(); ++i) {
    base_from_board.push_back(base_from_ee[i] * ee_from_camera * camera_from_board[i]);
    Rsum += base_from_board.back().R;
    tsum += base_from_board.back().t;
  }
  const Eigen::Matrix3d Rmean = nearest_rotation(Rsum);
  const Eigen::Vector3d tmean = tsum / double(base_from_board.size());
  HandEyeResult out;
  out.images = int(base_from_board.size());
  double rs = 0, ts = 0;
  for (const Pose& p : base_from_board) rs += rotation_angle_deg(p.R, Rmean), ts += (p.t - tmean).norm();
  out.rot_deg = rs / out.images;
  out.trans_mm = ts / out.images;
  return out;
}

void handeye() {
  std::printf("\n== Hand-eye consistency, ViSP eye-in-hand data (8 real images, 9x6 board, 23.6 mm) ==\n");
  const std::string dir = kData + "/visp-handeye/eye-in-hand";
  Camera cam;
  cam.fx = 607.5931, cam.fy = 607.5750, cam.cx = 323.4628, cam.cy = 243.2553;
  const cv::Size board(9, 6);
  Eigen::Matrix3Xd X(3, 54);
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 9; ++c) X.col(r * 9 + c) << c * 23.6, r * 23.6, 0;
  std::vector<Pose> robot, ours, ippe, iterative;
  for (int i = 1; i <= 8; ++i) {
    const cv::Mat im = cv::imread(dir + "/franka_image-" + std::to_string(i) + ".png", cv::IMREAD_GRAYSCALE);
    std::vector<cv::Point2f> corners;
    if (im.empty() || !cv::findChessboardCorners(im, board, corners)) {
      std::printf("  image %d: board not found\n", i);
      continue;
    }
    cv::cornerSubPix(im, corners, {11, 11}, {-1, -1}, {cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-4});
    Eigen::Matrix2Xd x(2, 54);
    for (int k = 0; k < 54; ++k) x.col(k) << corners[k].x, corners[k].y;
    const PoseEstimate e = estimate_pose(X, x, cam);
    if (e.status != PoseStatus::ok) {
      std::printf("  image %d: %s\n", i, to_string(e.status));
      continue;
    }
    robot.push_back(read_franka_pose(dir + "/franka_pose_rPe_" + std::to_string(i) + ".yaml"));
    ours.push_back(e.pose);
    cv::Mat r, t;
    cv::solvePnP(to_cv_points3(X), to_cv_points2(x), cv_K(cam), cv::noArray(), r, t, false, cv::SOLVEPNP_IPPE);
    ippe.push_back(from_cv(r, t));
    cv::solvePnP(to_cv_points3(X), to_cv_points2(x), cv_K(cam), cv::noArray(), r, t, false, cv::SOLVEPNP_ITERATIVE);
    iterative.push_back(from_cv(r, t));
    std::printf("  image %d: rms %.3f px, alternative rms %.2f px\n", i, e.rms_px, e.alternative_rms_px);
  }
  for (auto [name, poses] : {std::pair<const char*, std::vector<Pose>*>{"semtwin estimate_pose", &ours},
                             {"OpenCV solvePnP IPPE", &ippe},
                             {"OpenCV solvePnP ITERATIVE", &iterative}}) {
    const HandEyeResult h = hand_eye(robot, *poses);
    std::printf("  %-28s mean residual %.3f deg / %.2f mm over %d images (ViSP's tutorial: 0.46 deg / 5.4 mm)\n", name,
                h.rot_deg, h.trans_mm, h.images);
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::set<std::string> want(argv + 1, argv + argc);
  auto on = [&](const char* s) { return want.empty() || want.count(s); };
  cv::setNumThreads(1);  // single-threaded, like ours
#ifdef SEMTWIN_HAVE_VISP
  std::printf("peers: OpenCV %s, ViSP 3.5\n", CV_VERSION);
#else
  std::printf("peers: OpenCV %s (ViSP not found at build time)\n", CV_VERSION);
#endif
  if (on("pose")) pose_sweep();
  if (on("homography")) homography_synthetic();
  if (on("oxford")) oxford();
  if (on("seeds")) oxford_seeds();
  if (on("handeye")) handeye();
  return 0;
}
