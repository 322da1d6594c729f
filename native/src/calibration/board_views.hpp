// A planar chessboard seen in a set of images: its inner corners found to sub-pixel precision, with
// the corners' positions on the board (mm, z = 0). Calibration (intrinsics, hand-eye) starts here.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace semtwin::calibration {

// A chessboard by its inner corners (columns x rows, as OpenCV counts them) and square size.
struct Board {
  int columns = 9, rows = 6;
  double square_mm = 25.0;
  // The inner corners on the board, row by row (OpenCV's corner order), z = 0, mm.
  std::vector<cv::Point3f> corners_mm() const;
  // Throws InvalidInput unless columns, rows >= 2 (not both equal: a square board's corner order
  // flips between views) and square_mm > 0.
  void check() const;
};

// One image's detection: `found` false when the board was not seen (corners empty).
struct BoardView {
  std::string source;  // the image's path (or a caller's label)
  cv::Size image_size;
  bool found = false;
  std::vector<cv::Point2f> corners_px;  // OpenCV pixel convention, in corners_mm()'s order
  // "columns" or "rows" when the chessboard visibly continues past the corners found along that
  // direction: the board has more inner corners than stated (the detector finds a part of it).
  std::string continues_along;
};

// Throws InvalidInput naming the first view whose board continues past the stated size.
void check_board_size(const std::vector<BoardView>& views, const Board& board);

// Finds the board in a grey or colour image and refines its corners (sub-pixel). The refinement's
// window half-size is `corner_window_px`, or with 0 chosen per view: 0.4 of the closest spacing of
// two neighbouring corners, at most 11 (OpenCV's calibration sample's fixed 11, a 23 x 23 window,
// reaches past the next corner of a board seen small or obliquely: on the twin's renders of a
// known camera it left 1.15 px RMS where the adaptive window leaves 0.06 px).
BoardView detect_board(const cv::Mat& image, const Board& board, const std::string& source, int corner_window_px = 0);
// Reads the image first; throws InvalidInput naming the file when it cannot be read.
BoardView detect_board_in_file(const std::string& path, const Board& board, int corner_window_px = 0);

}  // namespace semtwin::calibration
