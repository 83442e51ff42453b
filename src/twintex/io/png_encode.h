// PNG encoding in parallel. An atlas is one image of tens of megapixels, written when every
// plane is done: libpng (through cv::imencode) deflates it on one core while the others wait.
// Here the rows are cut into strips of a fixed size, each strip filtered and deflated on its
// own (zlib, raw deflate ended by a sync flush, so the strips' streams concatenate into one
// zlib stream), and the Adler-32 checksums combined. The strips depend on the image alone, so
// the bytes are the same on any number of cores.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

namespace twintex {

// The PNG file of an 8-bit image with 1 (grey), 3 (BGR) or 4 (BGRA) channels: colour type 0, 2
// or 6, no interlacing, each row with the "Sub" filter (the one cv::imencode uses by default),
// deflate level 1 with run-length matching (likewise). std::invalid_argument for another type
// or an empty image.
std::vector<unsigned char> EncodePng(const cv::Mat& image);

}  // namespace twintex
