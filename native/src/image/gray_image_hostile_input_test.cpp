// Image files a frame grabber or a careless copy can leave behind (docs/reliability.md): a header
// claiming an absurd size, a float image with NaN, a truncated file. Each is refused with a message
// naming the file, and none allocates what its header claims.
#include <gtest/gtest.h>

#include <OpenImageIO/imageio.h>

#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/scratch_dir.hpp"
#include "image/gray_image.hpp"

namespace semtwin {
namespace {

std::string temp_path(const std::string& name) {
  const auto dir = scratch_dir("semtwin_gray_image_hostile_test");
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

void write_float_image(const std::string& path, const std::vector<float>& pixels, int width, int height) {
  auto out = OIIO::ImageOutput::create(path);
  ASSERT_TRUE(out) << OIIO::geterror();
  ASSERT_TRUE(out->open(path, OIIO::ImageSpec(width, height, 1, OIIO::TypeDesc::FLOAT)));
  ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, pixels.data()));
  out->close();
}

template <typename E>
std::string error_of(const std::string& path) {
  try {
    read_gray_image(path);
  } catch (const E& e) {
    return e.what();
  }
  return "";
}

TEST(GrayImageHostileInput, HeaderClaimingAHugeSizeIsRefusedBeforeAllocating) {
  // 100000 x 100000 would be 40 GB of floats.
  const std::string path = temp_path("huge.pgm");
  std::ofstream(path, std::ios::binary) << "P5\n100000 100000\n255\n" << std::string(64, '\x80');
  EXPECT_NE(error_of<InvalidInput>(path).find(path + "': 100000x100000 is larger than the 32 megapixels"),
            std::string::npos)
      << error_of<InvalidInput>(path);
}

TEST(GrayImageHostileInput, AHeaderClaimingAVeryLongSideIsRefusedBeforeDecoding) {
  // Under the 32 megapixels, but OpenImageIO would decode it in 256-row blocks: 11 GB for the
  // 10 747 905 x 1 EXR fuzz_image found (tests/data/hostile/wide_exr_oom.exr).
  const std::string path = temp_path("wide.exr");
  write_float_image(path, std::vector<float>(20000, 0.5f), 20000, 1);
  EXPECT_NE(error_of<InvalidInput>(path).find(path + "': 20000x1 has a side longer than the 16384 pixels"),
            std::string::npos)
      << error_of<InvalidInput>(path);
  const std::string found = std::string(SEMTWIN_TEST_DATA_DIR) + "/hostile/wide_exr_oom.exr";
  EXPECT_NE(error_of<InvalidInput>(found).find("10747905x1 has a side longer"), std::string::npos)
      << error_of<InvalidInput>(found);
}

TEST(GrayImageHostileInput, NotFinitePixelsAreRefusedNamingThePixel) {
  const std::string path = temp_path("nan.exr");
  std::vector<float> pixels(4 * 3, 0.5f);
  pixels[2 * 4 + 1] = std::numeric_limits<float>::quiet_NaN();
  write_float_image(path, pixels, 4, 3);
  EXPECT_NE(error_of<InvalidInput>(path).find("pixel (x=1, y=2) is not finite"), std::string::npos)
      << error_of<InvalidInput>(path);
  pixels[2 * 4 + 1] = 0.25f;
  write_float_image(path, pixels, 4, 3);
  EXPECT_NEAR(read_gray_image(path).at(1, 2), 255.0f * 0.25f, 1e-3);
}

TEST(GrayImageHostileInput, TruncatedFilesAreErrorsNamingTheFile) {
  const std::string whole = SEMTWIN_TEST_DATA_DIR "/live_replay/frame_0000.png";
  std::ifstream in(whole, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string path = temp_path("truncated.png");
  std::ofstream(path, std::ios::binary) << bytes.substr(0, bytes.size() / 3);
  EXPECT_NE(error_of<Error>(path).find(path), std::string::npos);
  std::ofstream(path, std::ios::binary) << bytes.substr(0, 20);  // not even a whole header
  EXPECT_NE(error_of<Error>(path).find("cannot read image '" + path), std::string::npos) << error_of<Error>(path);
}

}  // namespace
}  // namespace semtwin
