// Deterministic random numbers for the synthetic scenes: our own mappings of mt19937 output
// (std distributions are implementation-defined), so the same seed gives the same bytes.
#pragma once

#include <random>

namespace twintex::synth {

inline double Uniform(std::mt19937& rng, double a, double b) {
  return a + (b - a) * (rng() / 4294967296.0);
}

}  // namespace twintex::synth
