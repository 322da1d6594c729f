// Fuzzes image loading (image/gray_image.cpp, read_gray_image through OpenImageIO), as the live
// engine's image folders use it. The bytes go to a file named with the extension their magic
// number implies (png, jpg, tif, bmp, pgm/ppm, exr; OpenImageIO falls back to sniffing the
// others), so the corpus holds plain image files. OpenImageIO and the codecs are not instrumented:
// coverage counts semtwin's side, but a crash or an overflow into our buffers is still caught.
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include <OpenImageIO/imageio.h>

#include "core/error.hpp"
#include "image/gray_image.hpp"

namespace {

std::string extension_of(const std::string& b) {
  if (b.rfind("\x89PNG", 0) == 0) return ".png";
  if (b.rfind("\xff\xd8", 0) == 0) return ".jpg";
  if (b.rfind("II*", 0) == 0 || b.rfind("MM", 0) == 0) return ".tif";
  if (b.rfind("BM", 0) == 0) return ".bmp";
  if (b.rfind("P5", 0) == 0 || b.rfind("P2", 0) == 0) return ".pgm";
  if (b.rfind("P6", 0) == 0 || b.rfind("P3", 0) == 0) return ".ppm";
  if (b.rfind("v/1\x01", 0) == 0) return ".exr";
  return ".png";
}

// One scratch file per process (parallel fuzzing jobs do not share it), removed at exit.
std::string scratch_base() {
  const char* dir = std::getenv("TMPDIR");
  return std::string(dir && *dir ? dir : "/tmp") + "/semtwin_fuzz_image_" + std::to_string(getpid());
}
std::string last_written;
void remove_scratch() {
  if (!last_written.empty()) std::remove(last_written.c_str());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string base = scratch_base();
  static const bool once = [] {
    std::atexit(remove_scratch);
    // Only the reader the magic number implies: trying every other plugin on each corrupt input
    // costs ~0.1 s and fuzzes their own sniffing, not our loading.
    if (!std::getenv("SEMTWIN_FUZZ_ALL_READERS")) OIIO::attribute("try_all_readers", 0);
    return true;
  }();
  (void)once;
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  const std::string path = base + extension_of(bytes);
  if (path != last_written) remove_scratch();
  last_written = path;
  std::ofstream(path, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  try {
    const semtwin::GrayImage image = semtwin::read_gray_image(path);
    if (image.empty()) std::abort();
    for (int y = 0; y < image.height(); ++y)
      for (int x = 0; x < image.width(); ++x)
        if (!(image.at(x, y) >= 0.0f && image.at(x, y) <= 255.0f)) {
          std::fprintf(stderr, "accepted image has pixel %g at (%d, %d)\n", image.at(x, y), x, y);
          std::abort();
        }
  } catch (const semtwin::InvalidInput&) {
  } catch (const semtwin::Error&) {
  }
  return 0;
}
