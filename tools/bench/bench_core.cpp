#include "Bench.h"

#include "core/TriangleMesh.h"

namespace {
using namespace handvdb;
bench::Registration meshAreaReg("mesh_area", [](const bench::Options&, nlohmann::json& out) {
    TriangleMesh m;
    m.vertices = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)};
    m.triangles = {{0, 1, 2}};
    double a = 0;
    out["seconds"] = bench::bestSeconds([&] {
        for (int i = 0; i < 1000000; ++i)
            a += meshArea(m);
    });
    out["area"] = a / 1000000 / 3;
});
} // namespace
