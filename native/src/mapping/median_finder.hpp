// The median of a robust fit's absolute residuals, iteration after iteration: the element that
// std::nth_element puts at size / 2, found without selecting among all of them each time.
//
// The residuals' median moves little between iterations, so one pass counts the values below a
// band around the last median and gathers those inside it; selection then runs on the band, a
// small fraction of the values. A band that misses falls back to selecting among all of them.
// Either way the answer is the same element (selection within the band ranks it among exactly the
// values that can be it).
#pragma once

#include <cstddef>
#include <vector>

namespace semtwin::mapping {

class MedianFinder {
 public:
  // Reorders `values` (all >= 0, not empty) only when the band misses.
  double of(std::vector<double>& values);

 private:
  double last_ = -1;  // the previous median; < 0: none yet
  std::vector<double> band_;
};

}  // namespace semtwin::mapping
