// Test helper: small set-ups written in code, so that distances have closed forms.
#pragma once

#include <nlohmann/json.hpp>

#include <cmath>
#include <map>
#include <string>

#include "collision/collision_world.hpp"
#include "setup/setup.hpp"

namespace semtwin::test {

using nlohmann::json;

// A chamber without geometry and a marker body (plate and one cube) fixed at `marker_xyz`, far away
// from everything by default.
inline json scene(const json& marker_xyz = json::array({1000, 0, 0})) {
  json s;
  s["name"] = "test";
  s["bodies"] = json::array({{{"name", "chamber"}}, {{"name", "marker"}}});
  s["joints"] = json::array(
      {{{"name", "chamber.marker"}, {"type", "fixed"}, {"parent", "chamber"}, {"child", "marker"}, {"origin", {{"xyz", marker_xyz}}}}});
  s["camera"] = {{"resolution", {640, 480}}, {"focal_length_mm", 8}, {"pixel_pitch_mm", 0.01}, {"frame_rate_hz", 50}};
  s["marker"] = {{"body", "marker"}, {"plate", {10, 10, 1.96}}, {"cubes", {{"rows", 1}, {"cols", 1}, {"size", 0.5}}}};
  return s;
}

inline json shape(const std::string& type, const json& fields, const json& xyz = json::array({0, 0, 0}),
                  const json& rpy = json::array({0, 0, 0})) {
  json s = fields;
  s["type"] = type;
  s["origin"] = {{"xyz", xyz}, {"rpy", rpy}};
  return s;
}

// Adds a body with its shapes, carried on `parent` by a joint (fixed if `type` is "fixed").
inline void add_body(json& s, const std::string& name, const json& shapes, const std::string& type = "fixed",
                     const json& axis = json::array({1, 0, 0}), const json& xyz = json::array({0, 0, 0}),
                     const json& limits = json::array({-100, 100}), const std::string& parent = "chamber",
                     const json& rpy = json::array({0, 0, 0})) {
  s["bodies"].push_back({{"name", name}, {"shapes", shapes}});
  json j = {{"name", name + ".joint"}, {"type", type}, {"parent", parent}, {"child", name},
            {"origin", {{"xyz", xyz}, {"rpy", rpy}}}};
  if (type != "fixed") {
    j["axis"] = axis;
    j["limits"] = limits;
    j["step"] = 1e-6;
    j["home"] = 0.0;
  }
  s["joints"].push_back(j);
}

inline Setup parse(const json& s) { return parse_setup(s.dump(), "/", "test.json"); }

// The reference set-up, for tests on the real chamber's meshes.
inline const std::string kReference = std::string(SEMTWIN_SOURCE_DIR) + "/scenes/hitachi_s4500.json";
constexpr double kDeg = M_PI / 180;

// Home with the named joints moved.
inline Configuration at(const CollisionWorld& w, const std::map<std::string, double>& values) {
  return w.kinematics().with(w.kinematics().home(), values);
}

}  // namespace semtwin::test
