#pragma once
/// @file ImageCompare.h
/// @brief Compares two renders of the same view (e.g. an organ's mesh against its function).
/// A pixel is "covered" in an image when its centre ray hits a front-facing surface.

#include "io/PngIo.h"
#include "render/Renderer.h"

#include <cstddef>

namespace handvdb {

struct ImageComparison {
    size_t pixels = 0; ///< width * height
    size_t coveredA = 0;
    size_t coveredB = 0;
    size_t coveredBoth = 0; ///< covered in both
    size_t coveredOnlyA = 0;
    size_t coveredOnlyB = 0;
    size_t organMismatch = 0; ///< covered in both, first surface of a different organ index
    /// Silhouette mismatch in percent of the union: 100 * (onlyA + onlyB) / (covered in either);
    /// 0 when neither covers anything. This is the headline number (independent of how much
    /// background the view has).
    double silhouetteMismatchPercent = 0.0;
    /// The same count in percent of all the image's pixels.
    double silhouetteMismatchPercentOfImage = 0.0;
    /// |depthA - depthB| in mm over the pixels covered in both (0 when there are none).
    double meanDepthDifference = 0.0;
    double maxDepthDifference = 0.0;
};

/// @brief Silhouette and depth agreement of two renders; throws handvdb::Error when the sizes
/// differ.
ImageComparison compareRenders(const RenderImage& a, const RenderImage& b);

/// @brief Diff picture: white where neither covers, red where only a covers, blue where only b
/// covers; where both do, grey darkening to black as |depth difference| goes from 0 to
/// depthScaleMm (and black beyond). Throws handvdb::Error when the sizes differ.
PngImage diffImage(const RenderImage& a, const RenderImage& b, double depthScaleMm = 0.1);

} // namespace handvdb
