#include "calibration/board_views.hpp"

#include <algorithm>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.hpp"

namespace semtwin::calibration {
namespace {

double sample(const cv::Mat& grey, const cv::Point2f& p) {
  cv::Mat patch;
  cv::getRectSubPix(grey, cv::Size(1, 1), p, patch, CV_32F);
  return patch.at<float>(0, 0);
}

// The mean grey of a quadrant of one square's size beside a grid point (board units), through H.
double quadrant(const cv::Mat& grey, const cv::Mat& H, double gx, double gy, double sx, double sy) {
  std::vector<cv::Point2f> grid, px;
  for (double a : {0.15, 0.3, 0.45})
    for (double b : {0.15, 0.3, 0.45}) grid.emplace_back(float(gx + sx * a), float(gy + sy * b));
  cv::perspectiveTransform(grid, px, H);
  double sum = 0;
  for (const auto& p : px) sum += sample(grey, p);
  return sum / static_cast<double>(px.size());
}

// Past the last row or column of inner corners a board ends in its margin: the two quadrants
// beyond each grid point one square out are alike. Had the board more corners, they would be a
// black and a white square, as at every inner corner. Scored against the inner corners' contrast.
std::string continues_along(const cv::Mat& grey, const std::vector<cv::Point2f>& corners, int columns, int rows) {
  std::vector<cv::Point2f> grid;
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < columns; ++c) grid.emplace_back(float(c), float(r));
  const cv::Mat H = cv::findHomography(grid, corners);
  if (H.empty()) return "";
  double contrast = 0;
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < columns; ++c)
      contrast += std::abs(quadrant(grey, H, c, r, 1, 1) - quadrant(grey, H, c, r, 1, -1));
  contrast /= columns * rows;
  if (contrast < 5) return "";  // too little contrast to tell (the detector's own problem)
  auto beyond = [&](bool along_columns, int at) {
    double score = 0;
    const int n = along_columns ? rows : columns;
    for (int k = 0; k < n; ++k) {
      const double gx = along_columns ? at : k, gy = along_columns ? k : at;
      const double out = along_columns ? (at < 0 ? -1 : 1) : 0, out_y = along_columns ? 0 : (at < 0 ? -1 : 1);
      // The two quadrants on the far side of the point, either side of the grid line through it.
      const double a = along_columns ? quadrant(grey, H, gx, gy, out, 1) : quadrant(grey, H, gx, gy, 1, out_y);
      const double b = along_columns ? quadrant(grey, H, gx, gy, out, -1) : quadrant(grey, H, gx, gy, -1, out_y);
      score += std::abs(a - b);
    }
    return score / n / contrast;
  };
  const cv::Rect frame(0, 0, grey.cols, grey.rows);
  auto inside = [&](double gx, double gy) {
    std::vector<cv::Point2f> p;
    cv::perspectiveTransform(std::vector<cv::Point2f>{{float(gx), float(gy)}}, p, H);
    return frame.contains(cv::Point(int(p[0].x), int(p[0].y)));
  };
  constexpr double kAlike = 0.6;  // a continuing board scores about 1, a margin about 0
  for (int at : {-1, columns})
    if (inside(at, 0) && inside(at, rows - 1) && beyond(true, at) > kAlike) return "columns";
  for (int at : {-1, rows})
    if (inside(0, at) && inside(columns - 1, at) && beyond(false, at) > kAlike) return "rows";
  return "";
}

}  // namespace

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

BoardView detect_board(const cv::Mat& image, const Board& board, const std::string& source, int corner_window_px) {
  board.check();
  if (corner_window_px < 0 || corner_window_px > 50)
    throw InvalidInput("corner window: expected 0 (chosen per view) or a half-size of 1-50 px, got " +
                       std::to_string(corner_window_px));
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
  // about 0.1 px, which the reprojection error (a few tenths of a pixel) needs (window: header).
  double spacing = 1e300;
  for (int r = 0; r < board.rows; ++r)
    for (int c = 0; c < board.columns; ++c) {
      const cv::Point2f& p = view.corners_px[static_cast<std::size_t>(r * board.columns + c)];
      if (c + 1 < board.columns) spacing = std::min(spacing, double(cv::norm(p - view.corners_px[r * board.columns + c + 1])));
      if (r + 1 < board.rows) spacing = std::min(spacing, double(cv::norm(p - view.corners_px[(r + 1) * board.columns + c])));
    }
  const int half = corner_window_px > 0 ? corner_window_px : std::clamp(static_cast<int>(0.4 * spacing), 2, 11);
  cv::cornerSubPix(grey, view.corners_px, cv::Size(half, half), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 1e-4));
  view.continues_along = continues_along(grey, view.corners_px, board.columns, board.rows);
  return view;
}

BoardView detect_board_in_file(const std::string& path, const Board& board, int corner_window_px) {
  const cv::Mat image = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (image.empty()) throw InvalidInput(path + ": cannot be read as an image");
  return detect_board(image, board, path, corner_window_px);
}

}  // namespace semtwin::calibration

namespace semtwin::calibration {

void check_board_size(const std::vector<BoardView>& views, const Board& board) {
  for (const BoardView& v : views)
    if (v.found && !v.continues_along.empty())
      throw InvalidInput("wrong board size: in " + v.source + " the chessboard continues past the " +
                         std::to_string(board.columns) + "x" + std::to_string(board.rows) +
                         " inner corners given (it has more " + v.continues_along +
                         "): count the board's inner corners (not its squares) and give them as --board COLUMNSxROWS");
}

}  // namespace semtwin::calibration
