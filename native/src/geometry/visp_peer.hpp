// ViSP 3.5 peers for the geometry benchmark, compiled only when CMake finds ViSP (the benchmark
// then defines SEMTWIN_HAVE_VISP). Kept in their own unit so ViSP's headers meet nothing else.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace semtwin::bench {

// vpPose on marker points (mm; passed to ViSP in metres) and normalised image coordinates.
// virtual_vs: DEMENTHON_VIRTUAL_VS, else DEMENTHON. Returns false if ViSP throws.
bool visp_pose(const Eigen::Matrix3Xd& object_mm, const Eigen::Matrix2Xd& normalised, bool virtual_vs,
               Eigen::Matrix3d* R, Eigen::Vector3d* t_mm);

// vpHomography on pixel correspondences, dst ~ H src. method 0: DLT (normalised), 1: ransac,
// 2: robust (M-estimator).
bool visp_homography(const Eigen::Matrix2Xd& src, const Eigen::Matrix2Xd& dst, int method, double threshold_px,
                     Eigen::Matrix3d* H);

}  // namespace semtwin::bench
