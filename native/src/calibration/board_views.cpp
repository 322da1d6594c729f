#include "calibration/board_views.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.hpp"

namespace semtwin::calibration {

std::vector<cv::Point3f> Board::corners_mm() const {
  std::vector<cv::Point3f> out;
  out.reserve(static_cast<std::size_t>(columns * rows));
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < columns; ++c)
      out.emplace_back(static_cast<float>(c * square_mm), static_cast<float>(r * square_mm), 0.0f);
  return out;
}

void Board::check() const {
  if (columns < 2 || rows < 2)
    throw InvalidInput("board: expected at least 2x2 inner corners, got " + std::to_string(columns) + "x" +
                       std::to_string(rows));
  if (columns == rows)
    throw InvalidInput("board: a square board (" + std::to_string(columns) + "x" + std::to_string(rows) +
                       " inner corners) has no orientation of its own: use one with unequal sides");
  if (!(square_mm > 0)) throw InvalidInput("board: the square size must be positive, got " + std::to_string(square_mm));
}

BoardView detect_board(const cv::Mat& image, const Board& board, const std::string& source) {
  board.check();
  if (image.empty()) throw InvalidInput(source + ": empty image");
  cv::Mat grey;
  if (image.channels() == 3) cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  else if (image.channels() == 4) cv::cvtColor(image, grey, cv::COLOR_BGRA2GRAY);
  else if (image.channels() == 1) grey = image;
  else throw InvalidInput(source + ": expected a grey or BGR image, got " + std::to_string(image.channels()) + " channels");
  if (grey.depth() != CV_8U) {
    // 16-bit or float frames: scaled to 8 bits for the detector, whose thresholds assume 0-255.
    double lo = 0, hi = 0;
    cv::minMaxLoc(grey, &lo, &hi);
    grey.convertTo(grey, CV_8U, hi > lo ? 255.0 / (hi - lo) : 1.0, hi > lo ? -lo * 255.0 / (hi - lo) : 0.0);
  }
  BoardView view;
  view.source = source;
  view.image_size = grey.size();
  const cv::Size pattern(board.columns, board.rows);
  view.found = cv::findChessboardCorners(grey, pattern, view.corners_px,
                                         cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE);
  if (!view.found) {
    view.corners_px.clear();
    return view;
  }
  // The detector's corners are good to a pixel or so; the saddle-point refinement brings them to
  // about 0.1 px, which the reprojection error (a few tenths of a pixel) needs.
  cv::cornerSubPix(grey, view.corners_px, cv::Size(11, 11), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 0.01));
  return view;
}

BoardView detect_board_in_file(const std::string& path, const Board& board) {
  const cv::Mat image = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (image.empty()) throw InvalidInput(path + ": cannot be read as an image");
  return detect_board(image, board, path);
}

}  // namespace semtwin::calibration
