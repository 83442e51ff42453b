// libFuzzer: the image header reader and the decoder behind every photo, mask and texture.
#include "fuzz_util.h"
#include "twintex/core/error.h"
#include "twintex/io/image_io.h"

TWINTEX_FUZZ_TARGET({
  cv::Size size;
  const auto status = twintex::ParseImageHeader(data, "fuzz.img", &size);
  if (status == twintex::ImageHeaderStatus::kOk &&
      (size.width <= 0 || size.height <= 0 || size.width > twintex::kMaxImageSide))
    __builtin_trap();
  const cv::Mat image = twintex::DecodeImage(data, "fuzz.img", 1 + 3 * (data.size() % 2));
  if (image.empty()) __builtin_trap();
})
