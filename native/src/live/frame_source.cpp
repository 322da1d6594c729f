#include "live/frame_source.hpp"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <vector>

#include "core/error.hpp"

namespace semtwin::live {
namespace {

namespace fs = std::filesystem;

const std::vector<std::string> kImageExtensions = {".png", ".tif", ".tiff", ".jpg", ".jpeg", ".bmp", ".pgm", ".ppm", ".exr"};

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

bool is_image_path(const fs::path& p) {
  const std::string ext = lower(p.extension().string());
  return std::find(kImageExtensions.begin(), kImageExtensions.end(), ext) != kImageExtensions.end();
}

CapturedFrame read_image(int index, const fs::path& path) {
  CapturedFrame f;
  f.index = index;
  f.name = path.filename().string();
  try {
    f.image = read_gray_image(path.string());
    if (f.image.empty()) f.error = path.string() + ": empty image";
  } catch (const std::exception& e) {
    f.image = GrayImage();
    f.error = e.what();
  }
  return f;
}

class ImageFiles : public FrameSource {
 public:
  ImageFiles(std::vector<fs::path> files, SourceKind kind) : files_(std::move(files)), kind_(kind) {}
  std::optional<CapturedFrame> next() override {
    if (next_ >= files_.size()) return std::nullopt;
    const std::size_t i = next_++;
    return read_image(static_cast<int>(i), files_[i]);
  }
  SourceKind kind() const override { return kind_; }
  double native_rate_hz() const override { return 0; }
  int count() const override { return static_cast<int>(files_.size()); }

 private:
  std::vector<fs::path> files_;
  SourceKind kind_;
  std::size_t next_ = 0;
};

GrayImage gray_of(const cv::Mat& mat) {
  cv::Mat gray;
  if (mat.channels() == 3) cv::cvtColor(mat, gray, cv::COLOR_BGR2GRAY);
  else if (mat.channels() == 4) cv::cvtColor(mat, gray, cv::COLOR_BGRA2GRAY);
  else gray = mat;
  if (gray.depth() == CV_8U) return GrayImage::from_uint8(gray.ptr<std::uint8_t>(), gray.cols, gray.rows, static_cast<int>(gray.step1()));
  if (gray.depth() == CV_16U) return GrayImage::from_uint16(gray.ptr<std::uint16_t>(), gray.cols, gray.rows, static_cast<int>(gray.step1()));
  cv::Mat f;
  gray.convertTo(f, CV_32F, gray.depth() == CV_32F ? 1.0 : 1.0 / 255.0);
  return GrayImage::from_float32(f.ptr<float>(), f.cols, f.rows, static_cast<int>(f.step1()));
}

class Capture : public FrameSource {
 public:
  Capture(std::unique_ptr<cv::VideoCapture> cap, SourceKind kind, std::string label)
      : cap_(std::move(cap)), kind_(kind), label_(std::move(label)) {
    rate_ = cap_->get(cv::CAP_PROP_FPS);
    if (!(rate_ > 0 && rate_ < 10000)) rate_ = 0;
    const double n = cap_->get(cv::CAP_PROP_FRAME_COUNT);
    count_ = kind == SourceKind::video_file && n > 0 ? static_cast<int>(n) : -1;
  }
  std::optional<CapturedFrame> next() override {
    cv::Mat mat;
    bool ok = false;
    try {
      ok = cap_->read(mat);
    } catch (const cv::Exception& e) {
      end_reason_ = label_ + ": the stream failed: " + e.what();
      return std::nullopt;
    }
    if (!ok || mat.empty()) {
      if (kind_ != SourceKind::video_file || (count_ > 0 && index_ < count_))
        end_reason_ = label_ + ": the stream stopped delivering frames after " + std::to_string(index_);
      return std::nullopt;
    }
    CapturedFrame f;
    f.index = index_++;
    f.name = label_ + "#" + std::to_string(f.index);
    try {
      f.image = gray_of(mat);
    } catch (const std::exception& e) {
      f.error = f.name + ": " + e.what();
    }
    return f;
  }
  SourceKind kind() const override { return kind_; }
  double native_rate_hz() const override { return rate_; }
  int count() const override { return count_; }

 private:
  std::unique_ptr<cv::VideoCapture> cap_;
  SourceKind kind_;
  std::string label_;
  double rate_ = 0;
  int count_ = -1;
  int index_ = 0;
};

std::unique_ptr<FrameSource> open_capture(std::unique_ptr<cv::VideoCapture> cap, SourceKind kind, const std::string& spec) {
  if (!cap->isOpened())
    throw InvalidInput("frame source '" + spec + "': OpenCV cannot open it as a " +
                       (kind == SourceKind::device ? "camera" : kind == SourceKind::pipeline ? "pipeline" : "video"));
  return std::make_unique<Capture>(std::move(cap), kind, spec);
}

}  // namespace

const char* to_string(SourceKind kind) {
  switch (kind) {
    case SourceKind::device: return "device";
    case SourceKind::video_file: return "video file";
    case SourceKind::image_folder: return "image folder";
    case SourceKind::image_file: return "image file";
    case SourceKind::pipeline: return "pipeline";
  }
  return "?";
}

std::unique_ptr<FrameSource> open_frame_source(const std::string& spec) {
  if (spec.empty()) throw InvalidInput("frame source: empty; give a device number, /dev/videoN, a file or a folder");
  if (std::all_of(spec.begin(), spec.end(), [](unsigned char c) { return std::isdigit(c); }) && spec.size() < 4)
    return open_capture(std::make_unique<cv::VideoCapture>(std::stoi(spec), cv::CAP_ANY), SourceKind::device, spec);
  if (spec.rfind("/dev/", 0) == 0) {
    if (!fs::exists(spec)) throw InvalidInput("frame source '" + spec + "': no such device");
    return open_capture(std::make_unique<cv::VideoCapture>(spec, cv::CAP_V4L2), SourceKind::device, spec);
  }
  std::error_code ec;
  if (fs::is_directory(spec, ec)) {
    std::vector<fs::path> files;
    // Every image-named entry but a folder is a frame: one that cannot be read (a broken link, a
    // file vanished) comes back as an unreadable frame saying why, never silently skipped.
    for (const auto& entry : fs::directory_iterator(spec, ec)) {
      std::error_code kind_error;
      if (is_image_path(entry.path()) && !entry.is_directory(kind_error)) files.push_back(entry.path());
    }
    if (files.empty()) throw InvalidInput("frame source '" + spec + "': the folder holds no images (png, tif, jpg, bmp, pgm, ppm, exr)");
    std::sort(files.begin(), files.end());
    return std::make_unique<ImageFiles>(std::move(files), SourceKind::image_folder);
  }
  if (fs::is_regular_file(spec, ec)) {
    if (is_image_path(spec)) return std::make_unique<ImageFiles>(std::vector<fs::path>{spec}, SourceKind::image_file);
    return open_capture(std::make_unique<cv::VideoCapture>(spec, cv::CAP_ANY), SourceKind::video_file, spec);
  }
  // Neither a file nor a folder: a pipeline when it looks like one.
  if (spec.find('!') != std::string::npos)
    return open_capture(std::make_unique<cv::VideoCapture>(spec, cv::CAP_GSTREAMER), SourceKind::pipeline, spec);
  throw InvalidInput("frame source '" + spec + "': no such file, folder or device");
}

}  // namespace semtwin::live
