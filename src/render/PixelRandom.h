#pragma once
/// @file PixelRandom.h
/// @brief The renderer's random numbers: one small counter-based stream per pixel, the same
/// whatever the threading.

#include <cstdint>

namespace handvdb {

/// @brief Uniform doubles in [0, 1) from a SplitMix64 stream whose starting point is the
/// seed (a pixel's index) hashed. Hashing matters: streams started at seed x golden ratio
/// are the same Weyl sequence shifted by one step per pixel, so pixel i's second draw was
/// pixel i + 1's first, and neighbours along a row shared almost all of their ambient
/// occlusion directions (streaks along the image's rows in every render with AO).
class PixelRandom {
  public:
    explicit PixelRandom(uint64_t seed) : state_(mix(seed + kGolden)) {}
    double next() {
        state_ += kGolden;
        return double(mix(state_) >> 11) * (1.0 / 9007199254740992.0);
    }

  private:
    static constexpr uint64_t kGolden = 0x9E3779B97F4A7C15ull;
    // SplitMix64's finaliser (Steele, Lea and Flood 2014): a bijection that scatters
    // neighbouring inputs across the whole range.
    static uint64_t mix(uint64_t z) {
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return z ^ (z >> 31);
    }
    uint64_t state_;
};

} // namespace handvdb
