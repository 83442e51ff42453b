#include "twintex/io/png_encode.h"

#include <tbb/parallel_for.h>
#include <zlib.h>

#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace twintex {

namespace {

// Uncompressed bytes per strip: large enough that a strip's fresh deflate dictionary costs
// little (run-length matching reaches one pixel back anyway), small enough that an atlas makes
// dozens of strips for the cores.
constexpr size_t kStripBytes = size_t(1) << 20;

void PutBigEndian(uint32_t value, std::vector<unsigned char>* out) {
  for (int shift = 24; shift >= 0; shift -= 8) out->push_back((value >> shift) & 0xff);
}

// A chunk: length, type, data, CRC-32 of type and data.
void PutChunk(const char type[4], const unsigned char* data, size_t size,
              std::vector<unsigned char>* out) {
  PutBigEndian(static_cast<uint32_t>(size), out);
  const size_t type_at = out->size();
  out->insert(out->end(), type, type + 4);
  out->insert(out->end(), data, data + size);
  const uLong crc = crc32(0L, out->data() + type_at, static_cast<uInt>(size + 4));
  PutBigEndian(static_cast<uint32_t>(crc), out);
}

// Rows [y0, y1) in PNG order (RGB(A) for BGR(A)), each after its filter byte 1 ("Sub": each
// byte minus the same channel's byte one pixel left, modulo 256).
void FilterRows(const cv::Mat& image, int y0, int y1, std::vector<unsigned char>* out) {
  const int channels = image.channels(), row_bytes = image.cols * channels;
  out->resize(size_t(y1 - y0) * (row_bytes + 1));
  unsigned char* to = out->data();
  // PNG's channel order: BGR(A) -> RGB(A); grey stays.
  const int order[4] = {channels >= 3 ? 2 : 0, 1, channels >= 3 ? 0 : 2, 3};
  for (int y = y0; y < y1; ++y) {
    const unsigned char* from = image.ptr<unsigned char>(y);
    *to++ = 1;
    for (int x = 0; x < image.cols; ++x) {
      const unsigned char* pixel = from + x * channels;
      const unsigned char* left = pixel - channels;
      for (int c = 0; c < channels; ++c) {
        const unsigned char value = pixel[order[c]];
        *to++ = x == 0 ? value : static_cast<unsigned char>(value - left[order[c]]);
      }
    }
  }
}

struct Strip {
  std::vector<unsigned char> deflated;
  uLong adler = 1;
  size_t raw_bytes = 0;
};

// The strip's rows filtered and deflated (raw deflate): ended by a sync flush, so that the next
// strip's stream follows on a byte boundary, or by the final block for the last strip.
Strip DeflateStrip(const cv::Mat& image, int y0, int y1, bool last) {
  std::vector<unsigned char> raw;
  FilterRows(image, y0, y1, &raw);
  Strip s;
  s.raw_bytes = raw.size();
  s.adler = adler32(1L, raw.data(), static_cast<uInt>(raw.size()));
  z_stream z{};
  if (deflateInit2(&z, Z_BEST_SPEED, Z_DEFLATED, -15, 8, Z_RLE) != Z_OK)
    throw std::runtime_error("EncodePng: deflateInit2 failed");
  s.deflated.resize(deflateBound(&z, raw.size()) + 16);
  z.next_in = raw.data();
  z.avail_in = static_cast<uInt>(raw.size());
  z.next_out = s.deflated.data();
  z.avail_out = static_cast<uInt>(s.deflated.size());
  const int status = deflate(&z, last ? Z_FINISH : Z_SYNC_FLUSH);
  const bool done = last ? status == Z_STREAM_END : (status == Z_OK && z.avail_in == 0);
  s.deflated.resize(s.deflated.size() - z.avail_out);
  deflateEnd(&z);
  if (!done) throw std::runtime_error("EncodePng: deflate did not finish a strip");
  return s;
}

}  // namespace

std::vector<unsigned char> EncodePng(const cv::Mat& image) {
  if (image.empty() || image.depth() != CV_8U ||
      (image.channels() != 1 && image.channels() != 3 && image.channels() != 4))
    throw std::invalid_argument("EncodePng: an 8-bit image of 1, 3 or 4 channels is needed");
  const int channels = image.channels();
  const size_t row_bytes = size_t(image.cols) * channels + 1;
  const int rows_per_strip = static_cast<int>(std::max<size_t>(1, kStripBytes / row_bytes));
  const int strips = (image.rows + rows_per_strip - 1) / rows_per_strip;
  std::vector<Strip> deflated(strips);
  tbb::parallel_for(0, strips, [&](int k) {
    const int y0 = k * rows_per_strip, y1 = std::min(image.rows, y0 + rows_per_strip);
    deflated[k] = DeflateStrip(image, y0, y1, k + 1 == strips);
  });

  std::vector<unsigned char> out = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  std::vector<unsigned char> header;
  PutBigEndian(static_cast<uint32_t>(image.cols), &header);
  PutBigEndian(static_cast<uint32_t>(image.rows), &header);
  const unsigned char colour_type = channels == 1 ? 0 : channels == 3 ? 2 : 6;
  header.insert(header.end(), {8, colour_type, 0, 0, 0});
  PutChunk("IHDR", header.data(), header.size(), &out);
  size_t total = 0;
  for (const Strip& s : deflated) total += s.deflated.size();
  out.reserve(out.size() + total + 12 * size_t(strips) + 64);
  // One IDAT per strip: the zlib header (deflate, 32 KB window, fastest level) before the first
  // strip's data, the Adler-32 of all the filtered rows after the last's.
  uLong adler = 1;
  for (int k = 0; k < strips; ++k) {
    std::vector<unsigned char> data;
    if (k == 0) data = {0x78, 0x01};
    data.insert(data.end(), deflated[k].deflated.begin(), deflated[k].deflated.end());
    adler = k == 0 ? deflated[k].adler
                   : adler32_combine(adler, deflated[k].adler,
                                     static_cast<z_off_t>(deflated[k].raw_bytes));
    if (k + 1 == strips) PutBigEndian(static_cast<uint32_t>(adler), &data);
    std::vector<unsigned char>().swap(deflated[k].deflated);
    PutChunk("IDAT", data.data(), data.size(), &out);
  }
  PutChunk("IEND", nullptr, 0, &out);
  return out;
}

}  // namespace twintex
