#pragma once
/// @file PngIo.h
/// @brief 8-bit PNG images (RGB or RGBA) through libpng. Rows are stored top row first, pixels
/// interleaved (R, G, B[, A]).

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace handvdb {

struct PngImage {
    int width = 0;
    int height = 0;
    int channels = 3;            ///< 3 (RGB) or 4 (RGBA)
    std::vector<uint8_t> pixels; ///< width * height * channels bytes

    uint8_t* at(int x, int y) { return &pixels[(size_t(y) * width + x) * channels]; }
    const uint8_t* at(int x, int y) const { return &pixels[(size_t(y) * width + x) * channels]; }
};

/// @brief A colour channel in [0, 1] as a byte 0..255, rounded to nearest; values outside are
/// clamped and NaN gives 0.
inline uint8_t unitToByte(double v) {
    return uint8_t(std::lround((v > 0.0 ? std::min(v, 1.0) : 0.0) * 255.0));
}

/// @brief Writes an 8-bit RGB/RGBA PNG atomically (temporary file + rename). Throws handvdb::Error
/// for an inconsistent image or when the file cannot be written.
void writePng(const std::string& path, const PngImage& image);

/// @brief Reads a PNG as 8-bit RGB (channels = 3) or RGBA (channels = 4), converting whatever is
/// in the file. Throws handvdb::Error when the file is missing or not a valid PNG.
PngImage readPng(const std::string& path, int channels = 3);

} // namespace handvdb
