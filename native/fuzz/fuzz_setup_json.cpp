// Fuzzes the set-up description: JSON parsing and every validation rule (setup/setup.cpp).
// A document is either refused with InvalidInput or accepted; an accepted one must hold what the
// rest of the core relies on (finite poses, ordered limits, parents-first joints, unique names),
// or the fuzzer stops on it as on a crash.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <set>
#include <string>

#include "core/error.hpp"
#include "setup/setup.hpp"

namespace {

[[noreturn]] void broken(const std::string& what) {
  std::fprintf(stderr, "accepted set-up breaks an invariant: %s\n", what.c_str());
  std::abort();
}

void check_pose(const Eigen::Isometry3d& t, const std::string& what) {
  if (!t.matrix().allFinite()) broken(what + ": pose not finite");
  if (std::abs(t.linear().determinant() - 1.0) > 1e-6) broken(what + ": rotation not proper");
}

void check(const semtwin::Setup& s) {
  if (s.bodies.empty() || s.bodies.front().name != "chamber") broken("root is not the chamber");
  std::set<std::string> placed{"chamber"}, names;
  for (const semtwin::Joint& j : s.joints) {
    if (!placed.count(j.parent)) broken(j.name + ": parent after child");
    if (!placed.insert(j.child).second) broken(j.child + ": carried twice");
    if (!names.insert(j.name).second) broken(j.name + ": duplicate");
    check_pose(j.parent_from_joint, j.name);
    if (j.movable()) {
      if (!(j.lower < j.upper) || !std::isfinite(j.upper - j.lower)) broken(j.name + ": limits");
      if (!(j.step > 0) || !(j.home >= j.lower && j.home <= j.upper)) broken(j.name + ": step or home");
      if (std::abs(j.axis.norm() - 1.0) > 1e-9) broken(j.name + ": axis not unit");
    }
  }
  if (placed.size() != s.bodies.size()) broken("a body hangs on no joint");
  for (const semtwin::Body& b : s.bodies)
    for (const semtwin::Shape& shape : b.shapes) check_pose(shape.body_from_shape, b.name + " shape");
  const semtwin::Camera& c = s.camera;
  if (c.width <= 0 || c.height <= 0 || !c.K().allFinite()) broken("camera size or K");
  check_pose(c.body_from_camera, "camera");
  if (!(c.frame_rate_hz > 0)) broken("camera rate");
  if (s.marker.cube_top_centres().size() != static_cast<std::size_t>(s.marker.rows) * s.marker.cols)
    broken("marker grid");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    // Mesh shapes resolve against the mesh corpus, so a document naming one of its files gets on.
    check(semtwin::parse_setup(text, SEMTWIN_FUZZ_DIR "/corpus/mesh", "fuzz.json"));
  } catch (const semtwin::InvalidInput&) {
    // Refused with a message: what bad input must get. Anything else escapes and is a finding.
  }
  return 0;
}
