#pragma once
/// @file ContactSheet.h
/// @brief Many images of a sequence tiled into one PNG: each shrunk by a whole factor (box filter)
/// and labelled with its number in the tile's top-left corner.

#include "io/PngIo.h"

#include <string>
#include <vector>

namespace handvdb {

struct ContactSheetOptions {
    int columns = 6;    ///< tiles per row; rows are added as needed
    int shrink = 4;     ///< each image is reduced by this factor in x and y (>= 1)
    int gapPixels = 2;  ///< background between tiles
    int labelScale = 2; ///< pixel size of the 3x5 label font
};

/// @brief Tiles images (all RGB or RGBA of one size) row by row. labels (empty, or one per image)
/// are drawn in white on a dark box; only digits, '-' and ' ' are drawn (frame numbers), other
/// characters leave a gap. Throws handvdb::Error for no images, mixed sizes or bad options.
PngImage contactSheet(const std::vector<PngImage>& images, const std::vector<std::string>& labels,
                      const ContactSheetOptions& options = {});

} // namespace handvdb
