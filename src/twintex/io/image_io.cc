#include "twintex/io/image_io.h"

#include <fmt/format.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "twintex/io/file_util.h"

namespace twintex {
namespace fs = std::filesystem;

bool IsImageExtension(const fs::path& path) {
  const std::string ext = ToLower(path.extension().string());
  return ext == ".jpg" || ext == ".jpeg" || ext == ".png" || ext == ".tif" || ext == ".tiff" ||
         ext == ".bmp";
}

cv::Size ReadImageSize(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path, "image not found");
  const auto file_size = fs::file_size(path, ec);
  if (ec || file_size == 0) throw InputError(path, "image file is empty");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "cannot open image");
  unsigned char magic[8] = {0};
  in.read(reinterpret_cast<char*>(magic), 8);
  auto be16 = [](const unsigned char* p) { return (p[0] << 8) | p[1]; };
  if (magic[0] == 0x89 && magic[1] == 'P' && magic[2] == 'N' && magic[3] == 'G') {
    unsigned char ihdr[16];
    in.read(reinterpret_cast<char*>(ihdr), 16);
    if (!in || std::string(reinterpret_cast<char*>(ihdr + 4), 4) != "IHDR")
      throw InputError(path, "corrupt PNG header");
    auto be32 = [](const unsigned char* p) {
      return (uint32_t(p[0]) << 24) | (uint32_t(p[1]) << 16) | (uint32_t(p[2]) << 8) | p[3];
    };
    return cv::Size(static_cast<int>(be32(ihdr + 8)), static_cast<int>(be32(ihdr + 12)));
  }
  if (magic[0] == 0xFF && magic[1] == 0xD8) {
    // Walk the JPEG markers to the first start-of-frame.
    in.seekg(2);
    unsigned char m[4];
    while (in.read(reinterpret_cast<char*>(m), 2)) {
      if (m[0] != 0xFF) throw InputError(path, "corrupt JPEG (bad marker)");
      if (m[1] == 0xFF) {  // fill byte
        in.seekg(-1, std::ios::cur);
        continue;
      }
      if (m[1] == 0xD8 || (m[1] >= 0xD0 && m[1] <= 0xD7) || m[1] == 0x01) continue;
      if (!in.read(reinterpret_cast<char*>(m + 2), 2)) break;
      const int len = be16(m + 2);
      const bool sof = m[1] >= 0xC0 && m[1] <= 0xCF && m[1] != 0xC4 && m[1] != 0xC8 && m[1] != 0xCC;
      if (sof) {
        unsigned char f[5];
        if (!in.read(reinterpret_cast<char*>(f), 5)) break;
        return cv::Size(be16(f + 3), be16(f + 1));
      }
      if (len < 2) throw InputError(path, "corrupt JPEG (bad segment length)");
      in.seekg(len - 2, std::ios::cur);
    }
    throw InputError(path, "corrupt or truncated JPEG (no frame header)");
  }
  if (!cv::haveImageReader(path.string())) throw InputError(path, "not an image file (unknown format)");
  const cv::Mat img = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  if (img.empty()) throw InputError(path, "cannot decode image");
  return img.size();
}

cv::Mat ReadImage(const fs::path& path, int reduction) {
  int flag = cv::IMREAD_COLOR;
  switch (reduction) {
    case 1: break;
    case 2: flag = cv::IMREAD_REDUCED_COLOR_2; break;
    case 4: flag = cv::IMREAD_REDUCED_COLOR_4; break;
    case 8: flag = cv::IMREAD_REDUCED_COLOR_8; break;
    default: throw std::invalid_argument(fmt::format("ReadImage: bad reduction {}", reduction));
  }
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path, "image not found");
  const cv::Mat img = cv::imread(path.string(), flag);
  if (img.empty()) throw InputError(path, "cannot decode image (corrupt or unsupported format)");
  return img;
}

}  // namespace twintex
