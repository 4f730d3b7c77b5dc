#include "io/PngIo.h"

#include "core/Error.h"
#include "io/AtomicFile.h"

#include <png.h>

#include <cstring>

namespace handvdb {

// libpng's "simplified API" reports errors through png_image::message instead of longjmp, which
// keeps C++ objects on this stack safe.

void writePng(const std::string& path, const PngImage& image) {
    if (image.width <= 0 || image.height <= 0 || (image.channels != 3 && image.channels != 4) ||
        image.pixels.size() != size_t(image.width) * image.height * image.channels)
        throw Error(path + ": cannot write PNG: inconsistent image (" +
                    std::to_string(image.width) + "x" + std::to_string(image.height) + "x" +
                    std::to_string(image.channels) + ", " + std::to_string(image.pixels.size()) +
                    " bytes)");
    writeFileAtomically(path, [&](const std::string& tmpPath) {
        png_image png;
        std::memset(&png, 0, sizeof(png));
        png.version = PNG_IMAGE_VERSION;
        png.width = png_uint_32(image.width);
        png.height = png_uint_32(image.height);
        png.format = image.channels == 4 ? PNG_FORMAT_RGBA : PNG_FORMAT_RGB;
        const int ok = png_image_write_to_file(&png, tmpPath.c_str(), 0, image.pixels.data(),
                                               image.width * image.channels, nullptr);
        std::string message = png.message;
        png_image_free(&png);
        if (!ok) throw Error(path + ": cannot write PNG: " + message);
    });
}

PngImage readPng(const std::string& path, int channels) {
    if (channels != 3 && channels != 4)
        throw Error("readPng: channels must be 3 or 4, got " + std::to_string(channels));
    png_image png;
    std::memset(&png, 0, sizeof(png));
    png.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_file(&png, path.c_str())) {
        std::string message = png.message;
        png_image_free(&png);
        throw Error(path + ": cannot read PNG: " + message);
    }
    png.format = channels == 4 ? PNG_FORMAT_RGBA : PNG_FORMAT_RGB;
    PngImage image;
    image.width = int(png.width);
    image.height = int(png.height);
    image.channels = channels;
    image.pixels.resize(PNG_IMAGE_SIZE(png));
    if (!png_image_finish_read(&png, nullptr, image.pixels.data(), 0, nullptr)) {
        std::string message = png.message;
        png_image_free(&png);
        throw Error(path + ": cannot read PNG: " + message);
    }
    png_image_free(&png);
    return image;
}

} // namespace handvdb
