// Image files: size from the header without decoding, and decoding with clear errors.
#pragma once

#include <filesystem>
#include <opencv2/core.hpp>

namespace twintex {

// Width and height of a JPEG or PNG read from its header; other formats are decoded.
// InputError if missing, empty, or not an image.
cv::Size ReadImageSize(const std::filesystem::path& path);

// Decodes an 8-bit BGR image; `reduction` 1, 2, 4 or 8 decodes at reduced resolution (JPEG
// decodes directly at that size). InputError on a missing or corrupt file.
cv::Mat ReadImage(const std::filesystem::path& path, int reduction = 1);

// Whether the extension is one twintex reads as a photo (jpg, jpeg, png, tif, tiff, bmp).
bool IsImageExtension(const std::filesystem::path& path);

}  // namespace twintex
