// libFuzzer: the YAML configuration of `twintex texture`.
#include "fuzz_util.h"
#include "twintex/core/error.h"
#include "twintex/pipeline/texture_config.h"

TWINTEX_FUZZ_TARGET({ twintex::ParseTextureConfig(data, "fuzz.yaml"); })
