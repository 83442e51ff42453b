#include "twintex/io/image_io.h"

#include <fmt/format.h>
#include <zlib.h>

#include <cstring>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "twintex/io/file_util.h"

namespace twintex {
namespace fs = std::filesystem;
namespace {

uint32_t Be16(const unsigned char* p) { return (uint32_t(p[0]) << 8) | p[1]; }
uint32_t Be32(const unsigned char* p) {
  return (uint32_t(p[0]) << 24) | (uint32_t(p[1]) << 16) | (uint32_t(p[2]) << 8) | p[3];
}

void CheckSize(int64_t width, int64_t height, const fs::path& path) {
  if (width <= 0 || height <= 0)
    throw InputError(path, fmt::format("image header gives a size of {}x{}", width, height));
  if (width > kMaxImageSide || height > kMaxImageSide || width * height > kMaxImagePixels)
    throw InputError(path, fmt::format("image claims {}x{} pixels, beyond the limit of {} px a "
                                       "side and {} megapixels",
                                       width, height, kMaxImageSide, kMaxImagePixels >> 20));
}

bool IsPng(std::string_view d) { return d.size() >= 4 && std::memcmp(d.data(), "\x89PNG", 4) == 0; }
bool IsJpeg(std::string_view d) {
  return d.size() >= 2 && uint8_t(d[0]) == 0xFF && uint8_t(d[1]) == 0xD8;
}

// Every chunk of a PNG lies inside the file and matches its CRC, up to IEND: libpng would print
// its own error for a damaged chunk before OpenCV gives up, a second line on stderr.
void CheckPngChunks(std::string_view d, const fs::path& path) {
  size_t pos = 8;
  while (true) {
    if (pos + 12 > d.size()) throw InputError(path, "truncated PNG (no IEND chunk)");
    const uint32_t length = Be32(reinterpret_cast<const unsigned char*>(d.data() + pos));
    if (length > d.size() - pos - 12)
      throw InputError(path, "truncated PNG (a chunk runs past the end)");
    const auto* type = reinterpret_cast<const Bytef*>(d.data() + pos + 4);
    const uLong crc = crc32(crc32(0, nullptr, 0), type, length + 4);
    if (crc != Be32(reinterpret_cast<const unsigned char*>(d.data() + pos + 8 + length)))
      throw InputError(path, fmt::format("corrupt PNG (CRC error in chunk at byte {})", pos));
    if (std::memcmp(type, "IEND", 4) == 0) return;
    pos += 12 + length;
  }
}

// A JPEG marker with no length field (SOI, EOI, RSTn, TEM).
bool StandaloneMarker(uint8_t m) {
  return m == 0xD8 || m == 0xD9 || (m >= 0xD0 && m <= 0xD7) || m == 0x01;
}

}  // namespace

bool IsImageExtension(const fs::path& path) {
  const std::string ext = ToLower(path.extension().string());
  return ext == ".jpg" || ext == ".jpeg" || ext == ".png" || ext == ".tif" || ext == ".tiff" ||
         ext == ".bmp";
}

ImageHeaderStatus ParseImageHeader(std::string_view data, const fs::path& path, cv::Size* size) {
  const auto* d = reinterpret_cast<const unsigned char*>(data.data());
  const size_t n = data.size();
  if (IsPng(data)) {
    if (n < 24) return ImageHeaderStatus::kNeedMoreData;
    if (std::memcmp(d + 12, "IHDR", 4) != 0) throw InputError(path, "corrupt PNG header");
    const int64_t w = Be32(d + 16), h = Be32(d + 20);
    CheckSize(w, h, path);
    *size = cv::Size(int(w), int(h));
    return ImageHeaderStatus::kOk;
  }
  if (!IsJpeg(data)) return ImageHeaderStatus::kOtherFormat;
  // Walk the JPEG markers to the first start-of-frame.
  size_t pos = 2;
  while (true) {
    if (pos + 2 > n) return ImageHeaderStatus::kNeedMoreData;
    if (d[pos] != 0xFF) throw InputError(path, "corrupt JPEG (bad marker)");
    const uint8_t m = d[pos + 1];
    if (m == 0xFF) {  // fill byte
      ++pos;
      continue;
    }
    if (StandaloneMarker(m)) {
      if (m == 0xD9) throw InputError(path, "corrupt JPEG (no frame header)");
      pos += 2;
      continue;
    }
    if (pos + 4 > n) return ImageHeaderStatus::kNeedMoreData;
    const uint32_t len = Be16(d + pos + 2);
    if (len < 2) throw InputError(path, "corrupt JPEG (bad segment length)");
    const bool sof = m >= 0xC0 && m <= 0xCF && m != 0xC4 && m != 0xC8 && m != 0xCC;
    if (sof) {
      if (pos + 9 > n) return ImageHeaderStatus::kNeedMoreData;
      if (len < 8) throw InputError(path, "corrupt JPEG (short frame header)");
      CheckSize(Be16(d + pos + 7), Be16(d + pos + 5), path);
      *size = cv::Size(int(Be16(d + pos + 7)), int(Be16(d + pos + 5)));
      return ImageHeaderStatus::kOk;
    }
    if (m == 0xDA) throw InputError(path, "corrupt JPEG (scan before the frame header)");
    pos += 2 + len;
  }
}

bool JpegIsComplete(std::string_view data) {
  const auto* d = reinterpret_cast<const unsigned char*>(data.data());
  const size_t n = data.size();
  size_t pos = 2;
  while (pos + 2 <= n) {
    if (d[pos] != 0xFF) return false;
    const uint8_t m = d[pos + 1];
    if (m == 0xFF) {
      ++pos;
      continue;
    }
    if (m == 0xD9) return true;
    if (StandaloneMarker(m)) {
      pos += 2;
      continue;
    }
    if (pos + 4 > n) return false;
    pos += 2 + Be16(d + pos + 2);
    if (m != 0xDA) continue;
    // Entropy-coded data: 0xFF is followed by a stuffed 0x00, a restart marker, or a real marker.
    while (true) {
      const void* ff = pos < n ? std::memchr(d + pos, 0xFF, n - pos) : nullptr;
      if (!ff) return false;
      pos = static_cast<const unsigned char*>(ff) - d;
      if (pos + 1 >= n) return false;
      const uint8_t next = d[pos + 1];
      if (next == 0x00 || (next >= 0xD0 && next <= 0xD7) || next == 0xFF) {
        pos += next == 0xFF ? 1 : 2;
        continue;
      }
      break;  // a marker: EOI, or the tables and scan of a progressive JPEG
    }
  }
  return false;
}

cv::Size ReadImageSize(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path, "image not found");
  const auto file_size = fs::file_size(path, ec);
  if (ec || file_size == 0) throw InputError(path, "image file is empty");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "cannot open image");
  // The header is near the start; EXIF segments may push a JPEG's frame header back.
  std::string prefix(std::min<uintmax_t>(file_size, 256 << 10), '\0');
  in.read(prefix.data(), static_cast<std::streamsize>(prefix.size()));
  if (!in) throw InputError(path, "cannot read image");
  cv::Size size;
  ImageHeaderStatus status = ParseImageHeader(prefix, path, &size);
  if (status == ImageHeaderStatus::kNeedMoreData && prefix.size() < file_size)
    status = ParseImageHeader(ReadFileBytes(path), path, &size);
  if (status == ImageHeaderStatus::kOk) return size;
  if (status == ImageHeaderStatus::kNeedMoreData)
    throw InputError(path, "truncated image (the header runs past the end of the file)");
  if (!cv::haveImageReader(path.string()))
    throw InputError(path, "not an image file (unknown format)");
  return DecodeImage(ReadFileBytes(path), path).size();
}

cv::Mat DecodeImage(std::string_view data, const fs::path& path, int reduction, bool grayscale) {
  int flag = grayscale ? cv::IMREAD_GRAYSCALE : cv::IMREAD_COLOR;
  switch (reduction) {
    case 1:
      break;
    case 2:
      flag = grayscale ? cv::IMREAD_REDUCED_GRAYSCALE_2 : cv::IMREAD_REDUCED_COLOR_2;
      break;
    case 4:
      flag = grayscale ? cv::IMREAD_REDUCED_GRAYSCALE_4 : cv::IMREAD_REDUCED_COLOR_4;
      break;
    case 8:
      flag = grayscale ? cv::IMREAD_REDUCED_GRAYSCALE_8 : cv::IMREAD_REDUCED_COLOR_8;
      break;
    default:
      throw std::invalid_argument(fmt::format("DecodeImage: bad reduction {}", reduction));
  }
  if (data.empty()) throw InputError(path, "image file is empty");
  cv::Size size;
  const ImageHeaderStatus status = ParseImageHeader(data, path, &size);
  if (status == ImageHeaderStatus::kNeedMoreData)
    throw InputError(path, "truncated image (the header runs past the end of the file)");
  // Only the formats twintex reads as photos reach a decoder: OpenCV would otherwise guess among
  // all it was built with (DICOM, JPEG 2000, ...), and a fuzzed DICOM header crashed its reader.
  const bool tiff = data.size() >= 4 && (data.substr(0, 4) == std::string_view("II*\0", 4) ||
                                         data.substr(0, 4) == std::string_view("MM\0*", 4));
  const bool bmp = data.size() >= 2 && data.substr(0, 2) == "BM";
  if (!IsJpeg(data) && !IsPng(data) && !tiff && !bmp)
    throw InputError(path, "not a JPEG, PNG, TIFF or BMP image");
  if (IsJpeg(data) && !JpegIsComplete(data))
    throw InputError(path, "truncated or corrupt JPEG (no end-of-image marker after the scan)");
  if (IsPng(data)) CheckPngChunks(data, path);
  cv::Mat img;
  try {
    const cv::Mat buffer(1, static_cast<int>(std::min<size_t>(data.size(), INT32_MAX)), CV_8UC1,
                         const_cast<char*>(data.data()));
    img = cv::imdecode(buffer, flag);
  } catch (const cv::Exception& e) {
    throw InputError(path, "cannot decode image: " + e.err);
  }
  if (img.empty()) throw InputError(path, "cannot decode image (corrupt or unsupported format)");
  if (img.depth() != CV_8U) throw InputError(path, "not an 8-bit image");
  return img;
}

cv::Mat ReadImage(const fs::path& path, int reduction) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path, "image not found");
  return DecodeImage(ReadFileBytes(path), path, reduction);
}

cv::Mat ReadGrayImage(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path, "image not found");
  return DecodeImage(ReadFileBytes(path), path, 1, /*grayscale=*/true);
}

}  // namespace twintex
