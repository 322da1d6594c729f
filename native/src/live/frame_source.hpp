// Where live frames come from: a camera (device number or /dev/videoN), a video file, a folder of
// images (sorted by name), one image, or an OpenCV/GStreamer pipeline string. Files are replayed
// at a chosen rate, as a live camera would deliver them.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "image/gray_image.hpp"

namespace semtwin::live {

struct CapturedFrame {
  int index = 0;
  std::string name;
  GrayImage image;    // empty when the frame could not be read...
  std::string error;  // ...and this says why
};

enum class SourceKind { device, video_file, image_folder, image_file, pipeline };
const char* to_string(SourceKind kind);

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  // The next frame, or nullopt at the end of the stream (or when a device stops delivering).
  virtual std::optional<CapturedFrame> next() = 0;
  virtual SourceKind kind() const = 0;
  // Frames per second the source declares (a video's own rate), 0 when it has none.
  virtual double native_rate_hz() const = 0;
  // Whether the source is a recording (replayed at a rate) rather than a live stream.
  bool is_recording() const { return kind() != SourceKind::device && kind() != SourceKind::pipeline; }
  // A frame count when known (recordings), else -1.
  virtual int count() const { return -1; }
  // Why the stream ended early, when it did ("" at a normal end).
  const std::string& end_reason() const { return end_reason_; }

 protected:
  std::string end_reason_;
};

// Opens `spec`; throws InvalidInput naming it and why when it cannot be opened (no such file or
// device, an empty folder, a device that does not deliver).
std::unique_ptr<FrameSource> open_frame_source(const std::string& spec);

}  // namespace semtwin::live
