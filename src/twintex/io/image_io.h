// Image files: size from the header without decoding, and decoding with clear errors. Every
// image twintex reads (photos, masks, textures of a model) goes through here, so that a header
// claiming an absurd size is refused before anything is allocated.
#pragma once

#include <filesystem>
#include <opencv2/core.hpp>
#include <string_view>

namespace twintex {

// The largest image twintex decodes: 32768 px a side and 2^28 pixels (268 MP, about 800 MB as
// BGR); larger than any camera's photo. main() also gives OpenCV this limit for other formats.
inline constexpr int kMaxImageSide = 32768;
inline constexpr int64_t kMaxImagePixels = int64_t(1) << 28;

enum class ImageHeaderStatus { kOk, kOtherFormat, kNeedMoreData };

// Parses the size of a PNG or JPEG from the first bytes of the file (`data` may be a prefix).
// kOtherFormat for anything else, kNeedMoreData where the header runs past `data`. InputError
// for a corrupt header or a size beyond the limits above.
ImageHeaderStatus ParseImageHeader(std::string_view data, const std::filesystem::path& path,
                                   cv::Size* size);

// Whether a JPEG's entropy-coded data runs to its end-of-image marker (libjpeg decodes a
// truncated file with a grey bottom and only a warning).
bool JpegIsComplete(std::string_view data);

// Width and height of a JPEG or PNG read from its header; other formats are decoded.
// InputError if missing, empty, not an image, or beyond the size limits.
cv::Size ReadImageSize(const std::filesystem::path& path);

// Decodes an 8-bit JPEG, PNG, TIFF or BMP image held in memory (`grayscale` or BGR); `reduction` 1,
// 2, 4 or 8 decodes at reduced resolution (JPEG decodes directly at that size). InputError naming
// `path` when the data is corrupt, truncated or beyond the size limits.
cv::Mat DecodeImage(std::string_view data, const std::filesystem::path& path, int reduction = 1,
                    bool grayscale = false);

// Decodes an 8-bit BGR image file; see DecodeImage.
cv::Mat ReadImage(const std::filesystem::path& path, int reduction = 1);
// Decodes an 8-bit single-channel image file (masks).
cv::Mat ReadGrayImage(const std::filesystem::path& path);

// Whether the extension is one twintex reads as a photo (jpg, jpeg, png, tif, tiff, bmp).
bool IsImageExtension(const std::filesystem::path& path);

}  // namespace twintex
