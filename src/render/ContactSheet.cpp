#include "render/ContactSheet.h"

#include "core/Error.h"

#include <algorithm>

namespace handvdb {

namespace {

/// 3x5 glyphs, one row per 3 bits (bit 2 = left column), top row first.
const unsigned char* glyph(char c) {
    static const unsigned char digits[10][5] = {
        {7, 5, 5, 5, 7}, {2, 6, 2, 2, 7}, {7, 1, 7, 4, 7}, {7, 1, 7, 1, 7}, {5, 5, 7, 1, 1},
        {7, 4, 7, 1, 7}, {7, 4, 7, 5, 7}, {7, 1, 1, 1, 1}, {7, 5, 7, 5, 7}, {7, 5, 7, 1, 7}};
    static const unsigned char dash[5] = {0, 0, 7, 0, 0};
    if (c >= '0' && c <= '9') return digits[c - '0'];
    if (c == '-') return dash;
    return nullptr;
}

void fillRect(PngImage& img, int x0, int y0, int w, int h, const uint8_t rgb[3]) {
    for (int y = std::max(0, y0); y < std::min(img.height, y0 + h); ++y)
        for (int x = std::max(0, x0); x < std::min(img.width, x0 + w); ++x) {
            uint8_t* p = img.at(x, y);
            for (int c = 0; c < 3; ++c)
                p[c] = rgb[c];
            if (img.channels == 4) p[3] = 255;
        }
}

void drawLabel(PngImage& img, int x0, int y0, const std::string& text, int scale) {
    static const uint8_t dark[3] = {30, 30, 30}, white[3] = {255, 255, 255};
    const int advance = 4 * scale;
    fillRect(img, x0, y0, int(text.size()) * advance + scale, 7 * scale, dark);
    for (size_t i = 0; i < text.size(); ++i) {
        const unsigned char* g = glyph(text[i]);
        if (!g) continue;
        for (int row = 0; row < 5; ++row)
            for (int col = 0; col < 3; ++col)
                if (g[row] & (4 >> col))
                    fillRect(img, x0 + scale + int(i) * advance + col * scale,
                             y0 + scale + row * scale, scale, scale, white);
    }
}

} // namespace

PngImage contactSheet(const std::vector<PngImage>& images, const std::vector<std::string>& labels,
                      const ContactSheetOptions& options) {
    if (images.empty()) throw Error("contact sheet: no images");
    if (!labels.empty() && labels.size() != images.size())
        throw Error("contact sheet: " + std::to_string(labels.size()) + " labels for " +
                    std::to_string(images.size()) + " images");
    if (options.columns < 1 || options.shrink < 1 || options.gapPixels < 0 ||
        options.labelScale < 1)
        throw Error("contact sheet: columns, shrink and label scale must be >= 1, gap >= 0");
    const PngImage& first = images.front();
    for (const PngImage& im : images)
        if (im.width != first.width || im.height != first.height || im.channels != first.channels)
            throw Error("contact sheet: images differ in size or channels");
    const int s = options.shrink, tw = first.width / s, th = first.height / s;
    if (tw < 1 || th < 1) throw Error("contact sheet: shrink factor larger than the images");
    const int columns = std::min(options.columns, int(images.size()));
    const int rows = (int(images.size()) + columns - 1) / columns, gap = options.gapPixels;
    PngImage sheet;
    sheet.channels = first.channels;
    sheet.width = columns * tw + (columns + 1) * gap;
    sheet.height = rows * th + (rows + 1) * gap;
    sheet.pixels.assign(size_t(sheet.width) * sheet.height * sheet.channels, 0);
    static const uint8_t background[3] = {20, 20, 20};
    fillRect(sheet, 0, 0, sheet.width, sheet.height, background);
    for (size_t i = 0; i < images.size(); ++i) {
        const int ox = gap + int(i) % columns * (tw + gap),
                  oy = gap + int(i) / columns * (th + gap);
        const PngImage& im = images[i];
        for (int y = 0; y < th; ++y)
            for (int x = 0; x < tw; ++x) {
                uint8_t* out = sheet.at(ox + x, oy + y);
                for (int c = 0; c < im.channels; ++c) {
                    unsigned sum = 0;
                    for (int dy = 0; dy < s; ++dy)
                        for (int dx = 0; dx < s; ++dx)
                            sum += im.at(x * s + dx, y * s + dy)[c];
                    out[c] = uint8_t((sum + unsigned(s * s) / 2) / unsigned(s * s));
                }
            }
        if (!labels.empty() && !labels[i].empty())
            drawLabel(sheet, ox + 2, oy + 2, labels[i], options.labelScale);
    }
    return sheet;
}

} // namespace handvdb
