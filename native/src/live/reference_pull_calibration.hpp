// The reference pull (live/reference_pull.hpp) measured on the twin itself: its render at q taken
// as the frame, mapped against references rendered at q +- delta along each rotation joint. The
// caller renders and maps; this class plans the references and turns what they gave into the
// pull. On the reference set-up the rotations' pull measured so (full samples) and on captured
// frames agree within 0.02 deg per degree; with the engine's cheaper calibration renders tilt on
// tilt comes out 0.03-0.04 lower (docs/live.md).
//
//   PullCalibration c(tree, q, solved, render_at_q, 1.0);
//   while (!c.done()) { map c.frame() against a reference at c.next(); c.record(its measured joints); }
//   ReferencePull pull = c.result();
#pragma once

#include <optional>
#include <vector>

#include "image/gray_image.hpp"
#include "kinematics/kinematic_tree.hpp"
#include "live/reference_pull.hpp"

namespace semtwin::live {

class PullCalibration {
 public:
  // `solved`: the mapped joints (configuration indices), of which the revolute ones are measured.
  // Throws InvalidInput for an empty frame or a delta outside (0, 10] degrees.
  PullCalibration(const KinematicTree& tree, const Configuration& q, std::vector<int> solved, GrayImage frame,
                  double delta_deg);

  bool done() const { return step_ >= plan_.size(); }
  const GrayImage& frame() const { return frame_; }
  // Where the next reference is to be rendered (not done()).
  const Configuration& next() const { return plan_[step_]; }
  // The frame's full configuration as mapped against that reference, or nullopt when it was lost.
  void record(const std::optional<Configuration>& mapped);
  // Once done(): the pull, unknown when a mapping was lost or no joint turns.
  ReferencePull result() const;

 private:
  std::vector<int> solved_;
  std::vector<bool> wraps_;
  std::vector<int> measured_;  // positions in solved_ of the revolute joints, in plan order (+, -)
  std::vector<Configuration> plan_;
  std::vector<std::optional<Configuration>> mapped_;
  std::size_t step_ = 0;
  GrayImage frame_;
  double delta_;
};

}  // namespace semtwin::live
