#include "render/Renderer.h"

#include "core/Error.h"
#include "render/EmbreeScene.h"
#include "render/PixelRandom.h"
#include "render/Shading.h"

#include <tbb/blocked_range2d.h>
#include <tbb/parallel_for.h>

#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <limits>
#include <mutex>

namespace handvdb {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
/// mm: restart distance past a surface and offset of secondary-ray origins off it. Far above the
/// float precision of mesh vertices at hand coordinates (~1e-5 mm), far below any organ's size.
constexpr double kSurfaceEpsilon = 1e-2;

void orthonormalBasis(const Vec3& n, Vec3& t, Vec3& b) {
    t = (std::abs(n.x()) < 0.9 ? Vec3(1, 0, 0) : Vec3(0, 1, 0)).cross(n).normalized();
    b = n.cross(t);
}

struct Tracer {
    const RenderScene& scene;
    const EmbreeScene& embree;
    const RenderOptions& options;
    LightRig lights;

    double ambientVisibility(const Vec3& p, const Vec3& n, PixelRandom& rng) const {
        if (options.aoSamples <= 0) return 1.0;
        Vec3 t, b;
        orthonormalBasis(n, t, b);
        int open = 0;
        for (int s = 0; s < options.aoSamples; ++s) {
            // Cosine-weighted hemisphere direction.
            const double u1 = rng.next(), u2 = rng.next();
            const double r = std::sqrt(u1), phi = 2.0 * kPi * u2;
            const Vec3 d = (r * std::cos(phi) * t + r * std::sin(phi) * b + std::sqrt(1.0 - u1) * n)
                               .normalized();
            if (!embree.occluded(p, d, 0.0, options.aoRadius, EmbreeScene::kShadowMask)) ++open;
        }
        return double(open) / options.aoSamples;
    }

    /// Colour along one ray; first (if given) receives the first front-facing hit.
    Vec3 trace(const Vec3& eye, const Vec3& dir, PixelRandom& rng, SurfaceHit* first) const {
        Vec3 color = Vec3::Zero();
        double transmittance = 1.0;
        double tNear = 0.0;
        bool haveFirst = false;
        for (int layer = 0; layer < options.maxLayers && transmittance > 1e-3; ++layer) {
            const SurfaceHit hit = embree.intersect(eye, dir, tNear, kInf);
            if (!hit) break;
            tNear = hit.t + kSurfaceEpsilon;
            if (!hit.frontFacing) continue;
            if (!haveFirst) {
                haveFirst = true;
                if (first) *first = hit;
            }
            const SceneOrgan& organ = scene.organs[size_t(hit.organ)];
            if (organ.opacity <= 0.0) continue;
            const Vec3 p = eye + hit.t * dir;
            const Vec3 off = p + kSurfaceEpsilon * hit.faceNormal;
            const double key = options.shadows && embree.occluded(off, lights.keyDirection, 0.0,
                                                                  kInf, EmbreeScene::kShadowMask)
                                   ? 0.0
                                   : 1.0;
            const double ambient = ambientVisibility(off, hit.normal, rng);
            const Vec3 c = shadeSurface(organ.color, hit.normal, -dir, lights, key, ambient);
            color += transmittance * organ.opacity * c;
            transmittance *= 1.0 - organ.opacity;
        }
        return color + transmittance * options.background;
    }
};

} // namespace

RenderImage renderScene(const RenderScene& scene, const Camera& camera,
                        const RenderOptions& options) {
    if (camera.width <= 0 || camera.height <= 0) throw Error("render: image size must be positive");
    if (options.supersampling < 1 || options.supersampling > 8)
        throw Error("render: supersampling must be in 1..8, got " +
                    std::to_string(options.supersampling));
    if (!(options.march.minStep > 0.0) || !(options.march.maxStep >= options.march.minStep) ||
        !(options.march.tolerance > 0.0) || !(options.march.stepFraction > 0.0))
        throw Error("render: march steps and tolerance must be positive, min <= max");
    const EmbreeScene embree(scene, options.march);
    const Tracer tracer{scene, embree, options, cameraLightRig(camera)};

    RenderImage image;
    image.width = camera.width;
    image.height = camera.height;
    const size_t n = size_t(camera.width) * camera.height;
    image.rgb.assign(3 * n, 0);
    image.depth.assign(n, kInf);
    image.organ.assign(n, -1);

    const int tile = 16;
    const int tilesX = (camera.width + tile - 1) / tile, tilesY = (camera.height + tile - 1) / tile;
    const size_t totalTiles = size_t(tilesX) * tilesY;
    const bool showProgress = options.progress && isatty(STDERR_FILENO);
    std::atomic<size_t> doneTiles{0};
    std::mutex printMutex;
    int printedPercent = -1;
    const int s = options.supersampling;

    tbb::parallel_for(tbb::blocked_range2d<int>(0, tilesY, 1, 0, tilesX, 1), [&](const auto& r) {
        for (int ty = r.rows().begin(); ty < r.rows().end(); ++ty)
            for (int tx = r.cols().begin(); tx < r.cols().end(); ++tx) {
                for (int y = ty * tile; y < std::min(camera.height, (ty + 1) * tile); ++y)
                    for (int x = tx * tile; x < std::min(camera.width, (tx + 1) * tile); ++x) {
                        const size_t i = image.index(x, y);
                        PixelRandom rng{uint64_t(i)};
                        SurfaceHit first;
                        Vec3 color = Vec3::Zero();
                        if (s == 1) {
                            color = tracer.trace(camera.eye, camera.rayDirection(x + 0.5, y + 0.5),
                                                 rng, &first);
                        } else {
                            // The centre ray alone decides depth and organ, so that they do not
                            // depend on the supersampling.
                            const Vec3 d = camera.rayDirection(x + 0.5, y + 0.5);
                            double tNear = 0.0;
                            for (int layer = 0; layer < options.maxLayers; ++layer) {
                                const SurfaceHit h = embree.intersect(camera.eye, d, tNear, kInf);
                                if (!h) break;
                                if (h.frontFacing) {
                                    first = h;
                                    break;
                                }
                                tNear = h.t + kSurfaceEpsilon;
                            }
                            for (int a = 0; a < s; ++a)
                                for (int b = 0; b < s; ++b)
                                    color += tracer.trace(
                                        camera.eye,
                                        camera.rayDirection(x + (b + 0.5) / s, y + (a + 0.5) / s),
                                        rng, nullptr);
                            color /= double(s * s);
                        }
                        for (int c = 0; c < 3; ++c)
                            image.rgb[3 * i + c] = unitToByte(color[c]);
                        if (first) {
                            image.depth[i] = first.t;
                            image.organ[i] = first.organ;
                        }
                    }
                const size_t done = ++doneTiles;
                if (showProgress) {
                    const int percent = int(100 * done / totalTiles);
                    std::lock_guard<std::mutex> lock(printMutex);
                    if (percent != printedPercent) {
                        printedPercent = percent;
                        const int bars = percent * 40 / 100;
                        std::fprintf(stderr, "\rrender [%.*s%*s] %3d%%", bars,
                                     "########################################", 40 - bars, "",
                                     percent);
                        std::fflush(stderr);
                    }
                }
            }
    });
    if (showProgress) std::fprintf(stderr, "\n");
    return image;
}

PngImage toPngImage(const RenderImage& image, bool alpha) {
    PngImage png;
    png.width = image.width;
    png.height = image.height;
    png.channels = alpha ? 4 : 3;
    if (!alpha) {
        png.pixels = image.rgb;
        return png;
    }
    png.pixels.resize(size_t(image.width) * image.height * 4);
    for (size_t i = 0; i < size_t(image.width) * image.height; ++i) {
        for (int c = 0; c < 3; ++c)
            png.pixels[4 * i + c] = image.rgb[3 * i + c];
        png.pixels[4 * i + 3] = image.organ[i] >= 0 ? 255 : 0;
    }
    return png;
}

} // namespace handvdb
