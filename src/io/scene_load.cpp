#include "ntraycer/io/scene_load.h"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>

#include "ntraycer/core/error.h"
#include "ntraycer/core/overloaded.h"
#include "ntraycer/core/ray.h"
#include "ntraycer/io/file_ext.h"
#include "ntraycer/io/import.h"
#include "ntraycer/io/scene_json.h"
#include "ntraycer/scene/scene_validate.h"

namespace ntraycer {

namespace fs = std::filesystem;

namespace {

Aabb object_bounds(const ObjectDesc& o) {
    Aabb b;
    auto P = [&](const Vec3& p) { b.extend(Vec3(o.transform * glm::vec4(p, 1.f))); };
    std::visit(Overloaded{
                   [&](const SphereShape& s) {
                       float r = s.radius * glm::length(Vec3(o.transform[0]));
                       Vec3 c(o.transform * glm::vec4(s.center, 1.f));
                       b.extend(c - Vec3(r));
                       b.extend(c + Vec3(r));
                   },
                   [&](const QuadShape& q) {
                       P(q.origin);
                       P(q.origin + q.u);
                       P(q.origin + q.v);
                       P(q.origin + q.u + q.v);
                   },
                   [&](const TriangleShape& t) {
                       P(t.p0);
                       P(t.p1);
                       P(t.p2);
                   },
                   [&](const MeshShape& m) {
                       for (const Vec3& p : m.data->positions) P(p);
                   },
               },
               o.shape);
    return b;
}

/// A camera that sees the whole scene: from the front, a little right and above, fov 40.
CameraDesc framing_camera(const SceneDesc& d) {
    Aabb b;
    for (const auto& o : d.objects) b.extend(object_bounds(o));
    CameraDesc c;
    c.fov = 40.f;
    if (b.empty()) return c;
    Vec3 center = b.center();
    float radius = std::max(0.5f * glm::length(b.diagonal()), 1e-6f);
    float dist = radius / std::sin(glm::radians(c.fov * 0.5f)) * 1.05f;
    c.position = center + dist * glm::normalize(Vec3(0.35f, 0.3f, 1.f));
    c.look_at = center;
    c.up = Vec3(0.f, 1.f, 0.f);
    return c;
}

}  // namespace

bool is_model_file(const std::string& path) {
    std::string e = lower_extension(path);
    return e == ".gltf" || e == ".glb" || e == ".obj";
}

SceneDesc scene_for_model_file(const std::string& path) {
    SceneDesc d;
    d.file = path;
    ExternalRef e;
    e.where = path;
    e.path = path;
    e.use_camera = false;
    d.externals.push_back(e);
    d.auto_camera = true;  // replaced by the file's camera if it has one
    return d;
}

uint64_t scene_inputs_hash(const SceneDesc& d) {
    std::string all;
    std::vector<std::string> seen;
    for (const auto& f : d.input_files) {
        std::string key = fs::weakly_canonical(fs::path(f)).string();
        if (std::find(seen.begin(), seen.end(), key) != seen.end()) continue;
        seen.push_back(key);
        // Read in one call (an istreambuf_iterator copy is slow on large files).
        std::ifstream in(f, std::ios::binary | std::ios::ate);
        std::string bytes;
        if (in) {
            const std::streamoff size = in.tellg();
            in.seekg(0);
            if (size > 0) {
                bytes.resize(size_t(size));
                in.read(bytes.data(), size);
                bytes.resize(size_t(std::max<std::streamsize>(0, in.gcount())));
            }
        }
        // the file's name within its folder and its size delimit the bytes
        all += fs::path(f).filename().string() + ":" + std::to_string(bytes.size()) + ":";
        all += std::to_string(fnv1a64(bytes)) + ";";
    }
    return fnv1a64(all);
}

void load_external_files(SceneDesc& d, double max_file_bytes) {
    std::map<std::string, std::shared_ptr<ImportedModel>> cache;
    struct Offsets {
        uint32_t materials = 0, textures = 0, pbr_textures = 0;
    };
    std::map<std::string, Offsets> offsets;  // where each file's tables start in the scene's
    for (const ExternalRef& e : d.externals) {
        std::string key =
            fs::weakly_canonical(fs::path(e.path)).string() + "#r" + std::to_string(e.light_radius);
        auto& model = cache[key];
        if (!model) {
            try {
                ImportOptions opt;
                opt.light_radius = e.light_radius;
                opt.max_file_bytes = max_file_bytes;
                model = std::make_shared<ImportedModel>(load_model(e.path, opt));
            } catch (const SceneError& err) {
                throw SceneError(e.where == e.path
                                     ? std::string(err.what())
                                     : e.where + ": cannot import the file:\n  " + err.what());
            }
            const Offsets off{uint32_t(d.materials.size()), uint32_t(d.textures.size()),
                              uint32_t(d.pbr_textures.size())};
            offsets[key] = off;
            for (auto m : model->materials) {
                std::visit(
                    [&](auto& mat) {
                        if constexpr (requires { mat.texture; })
                            if (mat.texture >= 0) mat.texture += int32_t(off.textures);
                        if constexpr (requires { mat.textures; })
                            if (mat.textures >= 0) mat.textures += int32_t(off.pbr_textures);
                    },
                    m.material);
                d.materials.push_back(std::move(m));
            }
            for (const auto& t : model->textures) d.textures.push_back(t);
            for (PbrTextures pt : model->pbr_textures) {
                pt.for_each([&](TextureBinding& b) {
                    if (b.bound()) b.texture += int32_t(off.textures);
                });
                d.pbr_textures.push_back(pt);
            }
            for (const auto& f : model->report.files) d.input_files.push_back(f);
            d.import_summaries.push_back(model->report.summary());
            d.import_reports.push_back(model->report.full());
            for (const auto& w : model->report.warnings)
                d.warnings.push_back(e.path + ": warning: " + w);
        }
        uint32_t mat_offset = offsets[key].materials;
        bool similar = is_similarity(e.transform);
        for (const ObjectDesc& src : model->objects) {
            ObjectDesc o = src;
            o.transform = e.transform * src.transform;
            bool is_light_sphere = std::holds_alternative<SphereShape>(o.shape);
            o.material = (e.material >= 0 && !is_light_sphere) ? uint32_t(e.material)
                                                               : src.material + mat_offset;
            if (is_light_sphere && !similar)
                throw SceneError(
                    e.where +
                    ": the file has punctual lights (imported as spheres), so the transform "
                    "must be a similarity (uniform scale, rotation, translation)");
            d.objects.push_back(std::move(o));
        }
        bool take_camera = e.use_camera || (d.auto_camera && !model->cameras.empty());
        if (take_camera) {
            if (model->cameras.empty())
                throw SceneError(e.where + ": \"use_camera\" is true but the file has no camera");
            const ImportedCamera& ic = model->cameras.front();
            if (ic.orthographic)
                throw SceneError(e.where + ": the file's camera \"" + ic.name +
                                 "\" is orthographic; ntraycer supports perspective cameras only");
            CameraDesc c = ic.camera;
            c.position = Vec3(e.transform * glm::vec4(c.position, 1.f));
            c.look_at = Vec3(e.transform * glm::vec4(ic.camera.look_at, 1.f));
            c.up = glm::normalize(Vec3(e.transform * glm::vec4(c.up, 0.f)));
            d.camera = c;
            d.camera_aspect = ic.aspect;
            d.has_camera = true;
            d.auto_camera = false;
            if (ic.aspect > 0.f && d.file == e.path) {
                // A model rendered directly keeps its camera's aspect ratio: 512 pixels high.
                d.render.height = 512;
                d.render.width = std::max(1, int(std::lround(512.f * ic.aspect)));
            }
        }
    }
    if (d.auto_camera) {
        d.camera = framing_camera(d);
        d.has_camera = true;
    }
    // A model rendered directly is lit by a sky, whatever it emits itself (a model's lamps
    // light it from within; the sky is how a viewer sees it).
    if (d.file == (d.externals.empty() ? std::string() : d.externals.front().path)) {
        d.background.gradient = true;
        d.background.horizon = Color(1.f);
        d.background.zenith = Color(0.5f, 0.7f, 1.f);
    }
}

SceneDesc load_scene_file(const std::string& path, const LoadOptions& opt, LoadTimings* timings) {
    using clock = std::chrono::steady_clock;
    const auto t0 = clock::now();
    SceneDesc d = is_model_file(path) ? scene_for_model_file(path) : parse_scene_file(path);
    const auto t1 = clock::now();
    load_external_files(d, opt.max_file_bytes);
    const auto t2 = clock::now();
    validate_scene(d);
    if (timings) {
        timings->parse_seconds = std::chrono::duration<double>(t1 - t0).count();
        timings->load_seconds = std::chrono::duration<double>(t2 - t1).count();
    }
    return d;
}

}  // namespace ntraycer
