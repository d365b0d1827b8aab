#include "ntraycer/scene/scene_validate.h"

#include <cmath>

#include "ntraycer/core/error.h"
#include "ntraycer/core/overloaded.h"

namespace ntraycer {

namespace {

bool finite3(const Vec3& v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

/// The problems of one shape, as "what is wrong" phrases.
void check_shape(const Shape& shape, std::vector<std::string>& out) {
    std::visit(
        Overloaded{
            [&](const SphereShape& s) {
                if (!finite3(s.center)) out.push_back("the sphere's centre is not finite");
                if (!(s.radius > 0.f) || !std::isfinite(s.radius))
                    out.push_back("the sphere's radius is not a positive finite number");
            },
            [&](const QuadShape& q) {
                if (!finite3(q.origin) || !finite3(q.u) || !finite3(q.v))
                    out.push_back("the quad's corners are not finite");
            },
            [&](const TriangleShape& t) {
                if (!finite3(t.p0) || !finite3(t.p1) || !finite3(t.p2))
                    out.push_back("the triangle's vertices are not finite");
            },
            [&](const MeshShape& m) {
                const MeshData& d = *m.data;
                const size_t n = d.positions.size();
                if (d.indices.size() % 3 != 0)
                    out.push_back("the mesh has " + std::to_string(d.indices.size()) +
                                  " vertex indices, not a multiple of 3");
                for (uint32_t i : d.indices)
                    if (i >= n) {
                        out.push_back("a vertex index (" + std::to_string(i) +
                                      ") is not below the vertex count " + std::to_string(n));
                        break;
                    }
                if (!d.normals.empty() && d.normals.size() != n)
                    out.push_back("the mesh has " + std::to_string(d.normals.size()) +
                                  " normals for " + std::to_string(n) + " vertices");
                if (!d.uvs.empty() && d.uvs.size() != n)
                    out.push_back("the mesh has " + std::to_string(d.uvs.size()) +
                                  " texture coordinates for " + std::to_string(n) + " vertices");
                for (const Vec3& p : d.positions)
                    if (!finite3(p)) {
                        out.push_back("a vertex position is not finite");
                        break;
                    }
            },
        },
        shape);
}

}  // namespace

void validate_scene(const SceneDesc& d) {
    std::vector<std::string> problems;
    const std::string file = d.file.empty() ? std::string("<scene>") : d.file;
    if (d.objects.empty())
        problems.push_back(file + ": the scene has no geometry after loading its model files");
    if (!d.has_camera) problems.push_back(file + ": the scene has no camera");
    // An empty material table stands for one default material (RenderScene::build).
    const size_t materials = std::max<size_t>(d.materials.size(), 1);
    for (const MaterialDesc& m : d.materials)
        std::visit(
            [&](const auto& mat) {
                if constexpr (requires { mat.texture; })
                    if (mat.texture >= 0 && size_t(mat.texture) >= d.textures.size())
                        problems.push_back(file + ": material \"" + m.name + "\" names texture " +
                                           std::to_string(mat.texture) + " of " +
                                           std::to_string(d.textures.size()));
            },
            m.material);
    for (const ObjectDesc& o : d.objects) {
        std::vector<std::string> what;
        if (o.material >= materials)
            what.push_back("its material index " + std::to_string(o.material) + " is not below " +
                           std::to_string(materials));
        bool finite_transform = true;
        for (int c = 0; c < 4; ++c)
            finite_transform = finite_transform && finite3(Vec3(o.transform[c])) &&
                               std::isfinite(o.transform[c][3]);
        if (!finite_transform) what.push_back("its transform is not finite");
        check_shape(o.shape, what);
        for (const auto& w : what) problems.push_back(file + ": " + o.pointer + ": " + w);
    }
    if (problems.empty()) return;
    std::string msg;
    for (const auto& p : problems) msg += (msg.empty() ? "" : "\n") + p;
    throw SceneError(msg);
}

}  // namespace ntraycer
