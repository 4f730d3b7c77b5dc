#include "compare/HeatMap.h"

#include "core/Error.h"
#include "render/Shading.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

namespace handvdb {

namespace {

struct Stop {
    double t;
    double r, g, b;
};

// Blue (inside the other surface) to light grey (on it) to red (outside it).
constexpr Stop kStops[] = {{-1.0, 40, 70, 190},
                           {-0.5, 120, 160, 235},
                           {0.0, 230, 230, 230},
                           {0.5, 240, 150, 110},
                           {1.0, 190, 20, 30}};

/// 3 x 5 pixel glyphs for the colour bar's labels, one row per entry, bit 2 = left column.
struct Glyph {
    char c;
    unsigned char rows[5];
};
constexpr Glyph kGlyphs[] = {
    {'0', {7, 5, 5, 5, 7}}, {'1', {2, 6, 2, 2, 7}}, {'2', {7, 1, 7, 4, 7}}, {'3', {7, 1, 7, 1, 7}},
    {'4', {5, 5, 7, 1, 1}}, {'5', {7, 4, 7, 1, 7}}, {'6', {7, 4, 7, 5, 7}}, {'7', {7, 1, 1, 1, 1}},
    {'8', {7, 5, 7, 5, 7}}, {'9', {7, 5, 7, 1, 7}}, {'.', {0, 0, 0, 0, 2}}, {'-', {0, 0, 7, 0, 0}},
    {'+', {0, 2, 7, 2, 0}}, {'m', {0, 0, 7, 7, 5}}, {' ', {0, 0, 0, 0, 0}}};

void drawText(PngImage& img, int x0, int y0, int pixel, const std::string& text,
              const uint8_t color[3]) {
    for (size_t k = 0; k < text.size(); ++k) {
        const Glyph* g = nullptr;
        for (const Glyph& cand : kGlyphs)
            if (cand.c == text[k]) g = &cand;
        if (!g) continue;
        for (int row = 0; row < 5; ++row)
            for (int col = 0; col < 3; ++col) {
                if (!(g->rows[row] & (4 >> col))) continue;
                for (int dy = 0; dy < pixel; ++dy)
                    for (int dx = 0; dx < pixel; ++dx) {
                        const int x = x0 + int(k) * 4 * pixel + col * pixel + dx;
                        const int y = y0 + row * pixel + dy;
                        if (x < 0 || y < 0 || x >= img.width || y >= img.height) continue;
                        std::copy(color, color + 3, img.at(x, y));
                    }
            }
    }
}

int textWidth(const std::string& text, int pixel) {
    return int(text.size()) * 4 * pixel - pixel;
}

std::string label(double v) {
    char buf[32];
    const double a = std::abs(v);
    std::snprintf(buf, sizeof(buf), a >= 10 ? "%+.1f" : a >= 1 ? "%+.2f" : "%+.3f", v);
    return v == 0 ? std::string("0") : std::string(buf);
}

void drawColorBar(PngImage& img, double scale) {
    const int pixel = std::max(1, img.height / 300);
    const int barW = img.width * 3 / 5, barH = 6 * pixel;
    const int x0 = (img.width - barW) / 2;
    const int textH = 5 * pixel;
    const int y0 = img.height - barH - textH - 6 * pixel;
    if (barW < 10 || y0 < 0) return;
    for (int x = 0; x < barW; ++x) {
        const Rgb c = divergingColor((2.0 * (x + 0.5) / barW - 1.0) * scale, scale);
        for (int y = y0; y < y0 + barH; ++y) {
            uint8_t* p = img.at(x0 + x, y);
            p[0] = c.r;
            p[1] = c.g;
            p[2] = c.b;
        }
    }
    const uint8_t white[3] = {255, 255, 255};
    const int ty = y0 + barH + 2 * pixel;
    for (int k = 0; k < 3; ++k) {
        const double v = (k - 1) * scale;
        const std::string text = label(v) + (k == 2 ? " mm" : "");
        const int cx = x0 + k * (barW - 1) / 2;
        for (int y = y0 + barH; y < y0 + barH + pixel; ++y)
            for (int x = cx - pixel / 2; x <= cx + pixel / 2; ++x)
                if (x >= 0 && x < img.width) std::copy(white, white + 3, img.at(x, y));
        int tx = cx - textWidth(label(v), pixel) / 2;
        drawText(img, tx, ty, pixel, text, white);
    }
}

} // namespace

Rgb divergingColor(double value, double scale) {
    const double t = scale > 0 && std::isfinite(value) ? std::clamp(value / scale, -1.0, 1.0) : 0.0;
    size_t k = 0;
    while (k + 2 < std::size(kStops) && t > kStops[k + 1].t)
        ++k;
    const Stop& s0 = kStops[k];
    const Stop& s1 = kStops[k + 1];
    const double u = (t - s0.t) / (s1.t - s0.t);
    auto mix = [u](double a, double b) { return uint8_t(std::lround(a + u * (b - a))); };
    return Rgb{mix(s0.r, s1.r), mix(s0.g, s1.g), mix(s0.b, s1.b)};
}

std::vector<Rgb> divergingColors(const std::vector<double>& values, double scale) {
    std::vector<Rgb> c(values.size());
    for (size_t i = 0; i < values.size(); ++i)
        c[i] = divergingColor(values[i], scale);
    return c;
}

Camera closeUpCamera(const Vec3& spot, const Vec3& normal, double radiusMm, int width, int height) {
    const Vec3 n = normal.norm() > 0 ? Vec3(normal.normalized()) : Vec3(Vec3::UnitZ());
    const Vec3 up = std::abs(n.y()) < 0.9 ? Vec3(0, -1, 0) : Vec3(0, 0, 1);
    Aabb box;
    box.expand(spot - Vec3::Constant(radiusMm));
    box.expand(spot + Vec3::Constant(radiusMm));
    return framedCamera(lookAtCamera(spot + 4.0 * radiusMm * n, spot, up, 30.0, width, height),
                        box);
}

PngImage heatMapImage(const MeshDistanceQuery& surface, const std::vector<double>& vertexValues,
                      double scale, const Camera& camera, const HeatMapImageOptions& options) {
    const TriangleMesh& mesh = surface.mesh();
    if (vertexValues.size() != mesh.vertices.size())
        throw Error("heat map: " + std::to_string(vertexValues.size()) + " values for " +
                    std::to_string(mesh.vertices.size()) + " vertices");
    if (camera.width <= 0 || camera.height <= 0)
        throw Error("heat map: image size must be positive");
    const LightRig lights = cameraLightRig(camera);
    const bool haveNormals = mesh.normals.size() == mesh.vertices.size();

    PngImage img;
    img.width = camera.width;
    img.height = camera.height;
    img.channels = 3;
    img.pixels.assign(size_t(img.width) * img.height * 3, 0);
    constexpr double kInf = std::numeric_limits<double>::infinity();
    tbb::parallel_for(tbb::blocked_range<int>(0, img.height), [&](const auto& rows) {
        for (int y = rows.begin(); y < rows.end(); ++y)
            for (int x = 0; x < img.width; ++x) {
                const Vec3 dir = camera.rayDirection(x + 0.5, y + 0.5);
                Vec3 color = options.background;
                double tNear = 0.0;
                for (int layer = 0; layer < 64; ++layer) {
                    const MeshRayHit hit = surface.intersect(camera.eye, dir, tNear, kInf);
                    if (!hit) break;
                    tNear = hit.t + 1e-3;
                    const auto& tri = mesh.triangles[hit.triangle];
                    const Vec3 &a = mesh.vertices[tri[0]], &b = mesh.vertices[tri[1]],
                               &c = mesh.vertices[tri[2]];
                    const Vec3 faceNormal = (b - a).cross(c - a);
                    if (faceNormal.dot(dir) >= 0) continue; // only surfaces entered by the ray
                    const Vec3 p = camera.eye + hit.t * dir;
                    if (options.clip && (p - options.clipPoint).dot(options.clipNormal) > 0)
                        continue;
                    double v = 0;
                    Vec3 n = Vec3::Zero();
                    for (int k = 0; k < 3; ++k) {
                        v += hit.barycentric[k] * vertexValues[tri[k]];
                        if (haveNormals) n += hit.barycentric[k] * mesh.normals[tri[k]];
                    }
                    if (!(n.norm() > 0)) n = faceNormal;
                    const Rgb rgb = divergingColor(v, scale);
                    const Vec3 base(rgb.r / 255.0, rgb.g / 255.0, rgb.b / 255.0);
                    color = shadeSurface(base, n.normalized(), -dir, lights, 1.0, 1.0);
                    break;
                }
                uint8_t* px = img.at(x, y);
                for (int k = 0; k < 3; ++k)
                    px[k] = unitToByte(color[k]);
            }
    });
    if (options.colorBar) drawColorBar(img, scale);
    return img;
}

} // namespace handvdb
