// Set-up documents that once crashed, hung or were accepted with a broken value (found by review
// and by fuzz_setup_json; docs/reliability.md). Each must now be refused with a message naming the
// field, quickly, or, when valid, parsed correctly.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "core/error.hpp"
#include "setup/setup.hpp"

namespace semtwin {
namespace {

nlohmann::json reference_json() {
  std::ifstream in(std::string(SEMTWIN_SOURCE_DIR) + "/scenes/hitachi_s4500.json");
  std::stringstream s;
  s << in.rdbuf();
  return nlohmann::json::parse(s.str());
}

std::string error_of(const std::string& text) {
  try {
    parse_setup(text, std::string(SEMTWIN_SOURCE_DIR) + "/scenes", "hostile.json");
  } catch (const InvalidInput& e) {
    return e.what();
  }
  return "";
}
std::string error_of(const nlohmann::json& doc) { return error_of(doc.dump()); }

std::size_t joint_index(const nlohmann::json& doc, const std::string& name) {
  for (std::size_t i = 0; i < doc["joints"].size(); ++i)
    if (doc["joints"][i]["name"] == name) return i;
  throw std::logic_error("no joint " + name);
}

TEST(SetupHostileInput, MeshNameTooLongForTheSystemIsNotFoundNotAFilesystemError) {
  nlohmann::json doc = reference_json();
  // Was std::filesystem::filesystem_error (ENAMETOOLONG) out of is_regular_file.
  doc["bodies"][1]["shapes"] = {{{"type", "mesh"}, {"file", std::string(5000, 'a') + ".stl"}}};
  EXPECT_NE(error_of(doc).find("bodies[1].shapes[0].file: mesh file not found"), std::string::npos) << error_of(doc);
}

TEST(SetupHostileInput, PosesThatOverflowAreRefused) {
  nlohmann::json doc = reference_json();
  const std::size_t mount = joint_index(doc, "chamber.camera_mount");
  // Finite numbers whose distance overflows: the look-at was accepted as a NaN pose.
  doc["joints"][mount]["origin"] = {{"eye", {-1e308, 0, 0}}, {"target", {1e308, 0, 0}}};
  EXPECT_NE(error_of(doc).find("joints[" + std::to_string(mount) + "].origin: the pose is not finite"),
            std::string::npos)
      << error_of(doc);
  doc = reference_json();
  const std::size_t z = joint_index(doc, "stage.z");
  // The plain norm of this axis overflows: it was normalised to a zero axis and accepted.
  doc["joints"][z]["axis"] = {1e308, 1e308, 0};
  EXPECT_EQ(error_of(doc), "");
  doc["joints"][z]["axis"] = {1e308, 1e308, 1e308};
  EXPECT_EQ(error_of(doc), "");
  const semtwin::Setup s = parse_setup(doc.dump(), ".", "big_axis.json");
  EXPECT_NEAR(s.find_joint("stage.z")->axis.norm(), 1.0, 1e-12);
  doc = reference_json();
  doc["joints"][z]["limits"] = {-1e308, 1e308};
  EXPECT_NE(error_of(doc).find("limits: the range between the limits is not finite"), std::string::npos) << error_of(doc);
  doc = reference_json();
  doc["camera"]["focal_length_mm"] = 1e308;
  doc["camera"]["pixel_pitch_mm"] = 1e-300;
  EXPECT_NE(error_of(doc).find("camera.focal_length_mm: focal length over pixel pitch is not finite"),
            std::string::npos)
      << error_of(doc);
}

TEST(SetupHostileInput, SizesThatWouldExhaustMemoryAreRefused) {
  nlohmann::json doc = reference_json();
  // A million by a million tiny cubes fit on a big plate: 10^12 shapes were about to be made.
  doc["marker"]["plate"] = {1e300, 1e300, 1};
  doc["marker"]["cubes"] = {{"rows", 1000000}, {"cols", 1000000}, {"size", 1e-6}, {"gap", 0}};
  EXPECT_NE(error_of(doc).find("marker.cubes.rows: more than 100 rows"), std::string::npos) << error_of(doc);
  doc = reference_json();
  doc["camera"]["resolution"] = {1000000, 1000000};
  EXPECT_NE(error_of(doc).find("camera.resolution: 1000000x1000000 is more than 32 megapixels"), std::string::npos)
      << error_of(doc);
  const std::string huge = "{\"name\": \"" + std::string(5u << 20, 'x') + "\"}";
  EXPECT_NE(error_of(huge).find("more than the 4 MiB a set-up description may have"), std::string::npos);
}

TEST(SetupHostileInput, DeepNestingIsRefusedWithoutExhaustingTheStack) {
  const std::string deep = "{\"name\": \"deep\", \"description\": " + std::string(200000, '[') +
                           std::string(200000, ']') + "}";
  EXPECT_NE(error_of(deep).find("missing required field 'bodies'"), std::string::npos) << error_of(deep).substr(0, 200);
  const std::string unclosed = std::string(300000, '[');
  EXPECT_NE(error_of(unclosed).find("not valid JSON"), std::string::npos);
}

TEST(SetupHostileInput, NumbersBeyondDoubleAreInvalidJsonNotAnEscapingLibraryError) {
  // nlohmann throws out_of_range (not parse_error) for them: it escaped as a bare std::exception.
  std::string text = reference_json().dump();
  const std::string focal = "\"focal_length_mm\":8.5";
  ASSERT_NE(text.find(focal), std::string::npos);
  text.replace(text.find(focal), focal.size(), "\"focal_length_mm\":1e999");
  EXPECT_NE(error_of(text).find("hostile.json: not valid JSON: [json.exception.out_of_range.406] number overflow"),
            std::string::npos)
      << error_of(text);
}

TEST(SetupHostileInput, MaterialNamesHoldingNulAreReadAsThemselves) {
  nlohmann::json doc = reference_json();
  // "column\u0000x" was looked up as "column" and read the other material's fields.
  doc["materials"][std::string("column\0x", 8)] = {{"roughness", 2}};
  EXPECT_NE(error_of(doc).find("materials.column\\u0000x.roughness: must lie in [0, 1]"), std::string::npos)
      << error_of(doc);
  // Control characters in names and unknown keys are written out, not passed through.
  doc = reference_json();
  doc["colour\n\x01"] = 1;
  EXPECT_NE(error_of(doc).find("unknown field 'colour\\u000a\\u0001'"), std::string::npos) << error_of(doc);
}

TEST(SetupHostileInput, LongChainWrittenBackwardsComesOutParentsFirst) {
  nlohmann::json doc = reference_json();
  // 3000 extra bodies, each on the one before, the joints listed last link first.
  const int n = 3000;
  for (int i = 0; i < n; ++i) doc["bodies"].push_back({{"name", "link" + std::to_string(i)}});
  for (int i = n - 1; i >= 0; --i)
    doc["joints"].push_back({{"name", "link.j" + std::to_string(i)},
                             {"type", "fixed"},
                             {"parent", i == 0 ? std::string("chamber") : "link" + std::to_string(i - 1)},
                             {"child", "link" + std::to_string(i)}});
  const semtwin::Setup s = parse_setup(doc.dump(), ".", "chain.json");
  std::set<std::string> placed{"chamber"};
  for (const Joint& j : s.joints) {
    ASSERT_TRUE(placed.count(j.parent)) << j.name;
    placed.insert(j.child);
  }
  EXPECT_EQ(placed.size(), s.bodies.size());
  // The reference's own joints keep their file order (it is already parents first).
  EXPECT_EQ(s.joints.front().name, "chamber.column");
  // And a loop in the chain is still a loop.
  doc["joints"][doc["joints"].size() - 1]["parent"] = "link" + std::to_string(n - 1);
  EXPECT_NE(error_of(doc).find("loop"), std::string::npos) << error_of(doc);
}

TEST(SetupHostileInput, FolderGivenAsTheFileSaysSo) {
  try {
    load_setup(SEMTWIN_SOURCE_DIR "/scenes");
    FAIL() << "a folder was read as a set-up";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("is a folder, not a set-up file"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace semtwin
