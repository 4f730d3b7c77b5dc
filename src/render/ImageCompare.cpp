#include "render/ImageCompare.h"

#include "core/Error.h"

#include <algorithm>
#include <cmath>

namespace handvdb {

namespace {
void requireSameSize(const RenderImage& a, const RenderImage& b) {
    if (a.width != b.width || a.height != b.height)
        throw Error("compare renders: sizes differ (" + std::to_string(a.width) + "x" +
                    std::to_string(a.height) + " vs " + std::to_string(b.width) + "x" +
                    std::to_string(b.height) + ")");
}
} // namespace

ImageComparison compareRenders(const RenderImage& a, const RenderImage& b) {
    requireSameSize(a, b);
    ImageComparison c;
    c.pixels = size_t(a.width) * a.height;
    double sum = 0.0;
    for (size_t i = 0; i < c.pixels; ++i) {
        const bool ca = a.organ[i] >= 0, cb = b.organ[i] >= 0;
        c.coveredA += ca;
        c.coveredB += cb;
        if (ca && cb) {
            ++c.coveredBoth;
            if (a.organ[i] != b.organ[i]) ++c.organMismatch;
            const double d = std::abs(a.depth[i] - b.depth[i]);
            sum += d;
            c.maxDepthDifference = std::max(c.maxDepthDifference, d);
        } else if (ca) {
            ++c.coveredOnlyA;
        } else if (cb) {
            ++c.coveredOnlyB;
        }
    }
    const size_t mismatch = c.coveredOnlyA + c.coveredOnlyB;
    const size_t either = c.coveredBoth + mismatch;
    c.silhouetteMismatchPercent = either ? 100.0 * double(mismatch) / double(either) : 0.0;
    c.silhouetteMismatchPercentOfImage = c.pixels ? 100.0 * double(mismatch) / c.pixels : 0.0;
    c.meanDepthDifference = c.coveredBoth ? sum / double(c.coveredBoth) : 0.0;
    return c;
}

PngImage diffImage(const RenderImage& a, const RenderImage& b, double depthScaleMm) {
    requireSameSize(a, b);
    PngImage png;
    png.width = a.width;
    png.height = a.height;
    png.channels = 3;
    png.pixels.assign(size_t(a.width) * a.height * 3, 255);
    for (size_t i = 0; i < size_t(a.width) * a.height; ++i) {
        const bool ca = a.organ[i] >= 0, cb = b.organ[i] >= 0;
        uint8_t* p = &png.pixels[3 * i];
        if (ca && cb) {
            const double f =
                std::min(1.0, std::abs(a.depth[i] - b.depth[i]) / std::max(depthScaleMm, 1e-12));
            p[0] = p[1] = p[2] = uint8_t(std::lround(190.0 * (1.0 - f)));
        } else if (ca) {
            p[0] = 230, p[1] = 30, p[2] = 30;
        } else if (cb) {
            p[0] = 30, p[1] = 60, p[2] = 230;
        }
    }
    return png;
}

} // namespace handvdb
