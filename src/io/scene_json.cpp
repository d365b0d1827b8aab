#include "ntraycer/io/scene_json.h"

#include <filesystem>
#include <glm/gtc/matrix_transform.hpp>
#include <map>

#include "ntraycer/core/error.h"
#include "ntraycer/io/file_ext.h"
#include "ntraycer/io/input_file.h"
#include "ntraycer/io/json_reader.h"

namespace ntraycer {

uint64_t fnv1a64(const std::string& bytes) {
    uint64_t h = 0xcbf29ce484222325ull;
    for (unsigned char c : bytes) {
        h ^= c;
        h *= 0x100000001b3ull;
    }
    return h;
}

namespace {

const Range kAny{};
const Range kNonNeg{.min = 0.0};
const Range kUnit{.min = 0.0, .max = 1.0};
const Range kPositive{.min = 0.0, .min_open = true};

class SceneParser {
public:
    SceneParser(JsonContext& ctx, SceneDesc& out) : ctx_(ctx), out_(out) {}

    void run() {
        ObjectReader top(ctx_, ctx_.root(), "");
        if (!top.ok()) return;
        top.allow("$schema");
        top.number("version", 1, Range{.min = 1, .max = 1, .integer = true}, true);
        if (const Json* r = top.get("render")) parse_render(*r, top.ptr("render"));
        if (const Json* c = top.get("camera")) {
            parse_camera(*c, top.ptr("camera"));
            out_.has_camera = true;
        }
        if (const Json* b = top.get("background")) parse_background(*b, top.ptr("background"));
        if (const Json* e = top.get("effects")) {
            ObjectReader r(ctx_, *e, top.ptr("effects"));
            out_.effects.caustics = r.boolean("caustics", true);
            out_.effects.indirect = r.boolean("indirect", true);
            out_.effects.max_specular_depth = int(r.number(
                "max_specular_depth", -1, Range{.min = 0, .max = 100000, .integer = true}));
            r.finish();
        }
        if (const Json* m = top.get("materials")) parse_materials(*m, top.ptr("materials"));
        if (const Json* o = top.get("objects"))
            parse_objects(*o, top.ptr("objects"));
        else
            ctx_.error("", "missing required key \"objects\" (a non-empty array)");
        bool file_camera = false;
        for (const auto& e : out_.externals) file_camera = file_camera || e.use_camera;
        if (file_camera && out_.has_camera)
            ctx_.error(top.ptr("camera"),
                       "the scene has a \"camera\" block and a gltf object with \"use_camera\": "
                       "true; keep one");
        if (!out_.has_camera && !file_camera)
            ctx_.error("",
                       "missing required key \"camera\" (an object with \"type\", \"position\", "
                       "\"look_at\", ...), or a gltf object with \"use_camera\": true");
        top.finish();
    }

private:
    void parse_render(const Json& j, const std::string& p) {
        ObjectReader r(ctx_, j, p);
        RenderSettings& s = out_.render;
        s.width = int(r.number("width", s.width, Range{.min = 1, .max = 65536, .integer = true}));
        s.height =
            int(r.number("height", s.height, Range{.min = 1, .max = 65536, .integer = true}));
        s.spp = int(r.number("spp", s.spp, Range{.min = 1, .max = 1 << 24, .integer = true}));
        s.max_depth = int(
            r.number("max_depth", s.max_depth, Range{.min = 1, .max = 100000, .integer = true}));
        s.seed = uint64_t(
            r.number("seed", 0, Range{.min = 0, .max = 9007199254740992.0, .integer = true}));
        s.integrator = r.choice_of("integrator", s.integrator);
        s.sampler = r.choice_of("sampler", s.sampler);
        s.adaptive_threshold =
            r.number("adaptive_threshold", s.adaptive_threshold, Range{.min = 0, .max = 1});
        s.adaptive_min_spp = int(r.number("adaptive_min_spp", s.adaptive_min_spp,
                                          Range{.min = 2, .max = 1 << 24, .integer = true}));
        r.finish();
    }

    void parse_camera(const Json& j, const std::string& p) {
        ObjectReader r(ctx_, j, p);
        if (!r.ok()) return;
        CameraDesc& c = out_.camera;
        std::string type = r.choice("type", {"pinhole", "thin_lens"});
        if (type.empty()) return;
        c.thin_lens = type == "thin_lens";
        size_t before = ctx_.error_count();
        c.position = r.vec3("position", c.position, kAny, true);
        c.look_at = r.vec3("look_at", c.look_at, kAny, true);
        c.up = r.vec3("up", c.up);
        c.fov = float(r.number("fov", c.fov,
                               Range{.min = 0, .max = 180, .min_open = true, .max_open = true}));
        if (c.thin_lens) {
            c.aperture = float(r.number("aperture", 0.0, kNonNeg, true));
            c.focus_distance = float(r.number("focus_distance", 0.0, kPositive));
        }
        if (ctx_.error_count() == before) {
            Vec3 dir = c.look_at - c.position;
            if (glm::length(dir) == 0.f)
                ctx_.error(r.ptr("look_at"), "look_at must differ from position");
            else if (glm::length(glm::cross(glm::normalize(dir), c.up)) < 1e-6f)
                ctx_.error(r.ptr("up"), "up must not be zero or parallel to the viewing direction");
        }
        r.finish();
    }

    void parse_background(const Json& j, const std::string& p) {
        ObjectReader r(ctx_, j, p);
        if (!r.ok()) return;
        BackgroundDesc& b = out_.background;
        std::string type = r.choice("type", {"constant", "gradient"});
        if (type.empty()) return;
        b.gradient = type == "gradient";
        if (b.gradient) {
            b.horizon = r.vec3("horizon", b.horizon, kNonNeg, true);
            b.zenith = r.vec3("zenith", b.zenith, kNonNeg, true);
        } else {
            b.color = r.vec3("color", b.color, kNonNeg, true);
        }
        r.finish();
    }

    std::optional<Material> parse_material(const Json& j, const std::string& p) {
        ObjectReader r(ctx_, j, p);
        if (!r.ok()) return std::nullopt;
        std::string type = r.choice("type", material_type_names());
        if (type.empty()) return std::nullopt;
        size_t before = ctx_.error_count();
        // The alternative whose kName is `type`, read by its read_material overload below (a
        // material without one fails to compile).
        Material m;
        [&]<size_t... I>(std::index_sequence<I...>) {
            (void)((type == std::variant_alternative_t<I, Material>::kName
                        ? (m = read_material(r, std::variant_alternative_t<I, Material>{}), true)
                        : false) ||
                   ...);
        }
        (std::make_index_sequence<std::variant_size_v<Material>>{});
        r.finish();
        if (ctx_.error_count() != before) return std::nullopt;
        return m;
    }

    // One reader per material type: its keys, ranges and defaults as the schema states them.
    static Material read_material(ObjectReader& r, Lambertian) {
        return Lambertian{r.vec3("albedo", Color(0.8f), kUnit, true)};
    }
    static Material read_material(ObjectReader& r, Metal mt) {
        mt.albedo = r.vec3("albedo", mt.albedo, kUnit, true);
        mt.fuzz = float(r.number("fuzz", 0.0, kUnit));
        return mt;
    }
    static Material read_material(ObjectReader& r, Dielectric) {
        return Dielectric{float(r.number("ior", 1.5, kPositive, true))};
    }
    static Material read_material(ObjectReader& r, Emissive e) {
        e.radiance = r.vec3("emission", e.radiance, kNonNeg, true);
        e.two_sided = r.boolean("two_sided", false);
        e.albedo = r.vec3("albedo", e.albedo, kUnit);
        return e;
    }

    static Material read_material(ObjectReader& r, Pbr m) {
        m.base_color = r.vec3("base_color", m.base_color, kUnit);
        m.metallic = float(r.number("metallic", m.metallic, kUnit));
        m.roughness = float(r.number("roughness", m.roughness, kUnit));
        m.ior = float(r.number("ior", m.ior, Range{.min = 1.0, .max = 10.0}));
        m.specular = float(r.number("specular", m.specular, kUnit));
        m.specular_color = r.vec3("specular_color", m.specular_color, kNonNeg);
        m.transmission = float(r.number("transmission", m.transmission, kUnit));
        m.thin_walled = r.boolean("thin_walled", m.thin_walled);
        m.attenuation_color = r.vec3("attenuation_color", m.attenuation_color, kUnit);
        m.attenuation_distance = float(r.number("attenuation_distance", 1e30, kPositive));
        if (m.attenuation_distance >= 1e30f) m.attenuation_distance = kInfinity;
        m.clearcoat = float(r.number("clearcoat", m.clearcoat, kUnit));
        m.clearcoat_roughness =
            float(r.number("clearcoat_roughness", m.clearcoat_roughness, kUnit));
        m.emissive = r.vec3("emission", m.emissive, kNonNeg);
        m.two_sided = r.boolean("two_sided", m.two_sided);
        m.unlit = r.boolean("unlit", m.unlit);
        m.alpha = float(r.number("alpha", m.alpha, kUnit));
        m.alpha_mode = r.choice_of("alpha_mode", m.alpha_mode);
        m.alpha_cutoff = float(r.number("alpha_cutoff", m.alpha_cutoff, kUnit));
        return m;
    }

    void parse_materials(const Json& j, const std::string& p) {
        if (!j.is_object()) {
            ctx_.error(
                p, "expected an object mapping material names to materials, found " + json_kind(j));
            return;
        }
        for (auto it = j.begin(); it != j.end(); ++it) {
            std::string mp = p + "/" + it.key();
            auto m = parse_material(it.value(), mp);
            names_[it.key()] = uint32_t(out_.materials.size());
            out_.materials.push_back({it.key(), mp, m.value_or(Lambertian{})});
        }
    }

    uint32_t material_ref(ObjectReader& r) {
        const Json* v = r.get("material");
        std::string p = r.ptr("material");
        if (!v) {
            if (r.ok())
                ctx_.error(p.substr(0, p.rfind('/')),
                           "missing required key \"material\" (a material name or an inline "
                           "material object)");
            return 0;
        }
        if (v->is_string()) {
            std::string name = v->get<std::string>();
            auto it = names_.find(name);
            if (it != names_.end()) return it->second;
            std::vector<std::string> known;
            for (auto& [k, _] : names_) known.push_back(k);
            std::string hint = closest_match(name, known);
            std::string list;
            for (size_t i = 0; i < known.size(); ++i) list += (i ? ", \"" : "\"") + known[i] + "\"";
            ctx_.error(p,
                       "unknown material \"" + name + "\"" +
                           (hint.empty() ? "" : " (did you mean \"" + hint + "\"?)") +
                           "; defined materials: " + (known.empty() ? std::string("none") : list));
            return 0;
        }
        if (v->is_object()) {
            auto m = parse_material(*v, p);
            out_.materials.push_back({"<inline " + p + ">", p, m.value_or(Lambertian{})});
            return uint32_t(out_.materials.size() - 1);
        }
        ctx_.error(p,
                   "expected a material name or an inline material object, found " + json_kind(*v));
        return 0;
    }

    Mat4 parse_transform(const Json& j, const std::string& p) {
        ObjectReader r(ctx_, j, p);
        if (!r.ok()) return Mat4(1.f);
        if (const Json* m = r.get("matrix")) {
            for (const char* k : {"translate", "rotate", "scale"})
                if (r.has(k))
                    ctx_.error(r.ptr(k),
                               std::string("\"") + k + "\" cannot be combined with \"matrix\"");
            std::string mp = r.ptr("matrix");
            if (!m->is_array() || m->size() != 16) {
                ctx_.error(
                    mp, "expected an array of 16 numbers (row-major 4x4), found " + json_kind(*m));
                return Mat4(1.f);
            }
            Mat4 out(1.f);
            size_t before = ctx_.error_count();
            for (int row = 0; row < 4; ++row)
                for (int col = 0; col < 4; ++col)
                    out[col][row] =
                        float(read_number(ctx_, (*m)[size_t(row * 4 + col)],
                                          mp + "/" + std::to_string(row * 4 + col), 0, kAny));
            if (ctx_.error_count() != before) return Mat4(1.f);
            if (out[0][3] != 0.f || out[1][3] != 0.f || out[2][3] != 0.f || out[3][3] != 1.f)
                ctx_.error(
                    mp, "the last row of the matrix must be [0, 0, 0, 1] (affine transforms only)");
            else if (std::abs(glm::determinant(Mat4(out))) < 1e-20f)
                ctx_.error(mp, "the matrix is singular (determinant 0)");
            r.finish();
            return out;
        }
        Vec3 t = r.vec3("translate", Vec3(0.f));
        Vec3 rot = r.vec3("rotate", Vec3(0.f));
        Vec3 s(1.f);
        if (const Json* sv = r.get("scale")) {
            Range nz{};
            if (sv->is_number())
                s = Vec3(float(read_number(ctx_, *sv, r.ptr("scale"), 1, nz)));
            else
                s = read_vec3(ctx_, *sv, r.ptr("scale"), Vec3(1.f), nz);
            if (s.x == 0.f || s.y == 0.f || s.z == 0.f)
                ctx_.error(r.ptr("scale"), "scale must not be zero");
        }
        r.finish();
        // world = T * Rz * Ry * Rx * S: scale first, then rotate about X, Y, Z, then translate.
        Mat4 m = glm::translate(Mat4(1.f), t);
        m = glm::rotate(m, glm::radians(rot.z), Vec3(0, 0, 1));
        m = glm::rotate(m, glm::radians(rot.y), Vec3(0, 1, 0));
        m = glm::rotate(m, glm::radians(rot.x), Vec3(1, 0, 0));
        return glm::scale(m, s);
    }

    void parse_objects(const Json& j, const std::string& p) {
        if (!j.is_array()) {
            ctx_.error(p, "expected a non-empty array of objects, found " + json_kind(j));
            return;
        }
        if (j.empty()) ctx_.error(p, "the scene is empty: \"objects\" needs at least one object");
        for (size_t i = 0; i < j.size(); ++i) parse_object(j[i], p + "/" + std::to_string(i));
    }

    void parse_object(const Json& j, const std::string& p) {
        ObjectReader r(ctx_, j, p);
        if (!r.ok()) return;
        std::string type = r.choice("type", {"sphere", "quad", "triangle", "mesh", "gltf"});
        if (type.empty()) return;
        r.string("name", "");
        size_t before = ctx_.error_count();
        if (type == "gltf" || (type == "mesh" && r.has("file")))
            return parse_external(r, type == "gltf");
        ObjectDesc o;
        o.pointer = p;
        if (type == "sphere") {
            SphereShape s;
            s.center = r.vec3("center", Vec3(0.f), kAny, true);
            s.radius = float(r.number("radius", 1, kPositive, true));
            o.shape = s;
        } else if (type == "quad") {
            QuadShape q;
            q.origin = r.vec3("origin", Vec3(0.f), kAny, true);
            q.u = r.vec3("u", Vec3(1, 0, 0), kAny, true);
            q.v = r.vec3("v", Vec3(0, 1, 0), kAny, true);
            if (ctx_.error_count() == before && glm::length(glm::cross(q.u, q.v)) == 0.f)
                ctx_.error(p, "degenerate quad: u and v are zero or parallel");
            o.shape = q;
        } else if (type == "triangle") {
            TriangleShape t{};
            const Json* v = r.get("vertices");
            std::string vp = r.ptr("vertices");
            if (!v)
                ctx_.error(p, "missing required key \"vertices\" (an array of 3 points)");
            else if (!v->is_array() || v->size() != 3)
                ctx_.error(vp, "expected an array of 3 points, found " + json_kind(*v));
            else {
                t.p0 = read_vec3(ctx_, (*v)[0], vp + "/0", Vec3(0.f), kAny);
                t.p1 = read_vec3(ctx_, (*v)[1], vp + "/1", Vec3(0.f), kAny);
                t.p2 = read_vec3(ctx_, (*v)[2], vp + "/2", Vec3(0.f), kAny);
                if (ctx_.error_count() == before &&
                    glm::length(glm::cross(t.p1 - t.p0, t.p2 - t.p0)) == 0.f)
                    ctx_.error(vp, "degenerate triangle: the vertices are collinear");
            }
            o.shape = t;
        } else {
            o.shape = parse_mesh(r, p);
        }
        if (const Json* t = r.get("transform"))
            o.transform = parse_transform(*t, r.ptr("transform"));
        o.material = material_ref(r);
        r.finish();
        if (auto* s = std::get_if<SphereShape>(&o.shape); s && r.has("transform"))
            check_similarity(o.transform, r.ptr("transform"));
        if (ctx_.error_count() == before) out_.objects.push_back(std::move(o));
    }

    /// A mesh or glTF file placed in the scene; loaded later by load_external_files.
    void parse_external(ObjectReader& r, bool gltf) {
        size_t before = ctx_.error_count();
        ExternalRef e;
        std::string file = r.string("file");
        std::string fp = r.ptr("file");
        namespace fs = std::filesystem;
        std::string ext = lower_extension(file);
        if (!file.empty()) {
            if (gltf && ext != ".gltf" && ext != ".glb")
                ctx_.error(fp, "a gltf object needs a .gltf or .glb file, found \"" + file + "\"");
            else if (!gltf && ext != ".obj" && ext != ".gltf" && ext != ".glb")
                ctx_.error(fp, "a mesh file must be .obj, .gltf or .glb, found \"" + file + "\"");
            fs::path base = fs::path(out_.file).parent_path();
            e.path = (fs::path(file).is_absolute() ? fs::path(file) : base / file)
                         .lexically_normal()
                         .string();
        }
        if (gltf) {
            e.use_camera = r.boolean("use_camera", false);
            e.light_radius = float(r.number("light_radius", 0.05, kPositive));
        }
        if (const Json* t = r.get("transform"))
            e.transform = parse_transform(*t, r.ptr("transform"));
        if (r.has("material")) e.material = int32_t(material_ref(r));
        r.finish();
        e.where = ctx_.where(fp);
        if (ctx_.error_count() == before) out_.externals.push_back(std::move(e));
    }

    void check_similarity(const Mat4& m, const std::string& p) {
        if (!is_similarity(m))
            ctx_.error(p,
                       "a sphere's transform must keep it a sphere (uniform scale, rotation and "
                       "translation only)");
    }

    MeshShape parse_mesh(ObjectReader& r, const std::string& p) {
        auto m = std::make_shared<MeshData>();
        const Json* pos = r.get("positions");
        const Json* idx = r.get("indices");
        std::string pp = r.ptr("positions"), ip = r.ptr("indices");
        if (!pos)
            ctx_.error(p, "missing required key \"positions\" (an array of [x, y, z] points)");
        else if (!pos->is_array() || pos->empty())
            ctx_.error(pp,
                       "expected a non-empty array of [x, y, z] points, found " + json_kind(*pos));
        else
            for (size_t i = 0; i < pos->size(); ++i)
                m->positions.push_back(
                    read_vec3(ctx_, (*pos)[i], pp + "/" + std::to_string(i), Vec3(0.f), kAny));
        if (const Json* nrm = r.get("normals")) {
            std::string np = r.ptr("normals");
            if (!nrm->is_array() || nrm->size() != m->positions.size())
                ctx_.error(np, "expected one [x, y, z] normal per position (" +
                                   std::to_string(m->positions.size()) + "), found " +
                                   json_kind(*nrm));
            else
                for (size_t i = 0; i < nrm->size(); ++i)
                    m->normals.push_back(
                        read_vec3(ctx_, (*nrm)[i], np + "/" + std::to_string(i), Vec3(0.f), kAny));
        }
        if (!idx)
            ctx_.error(p,
                       "missing required key \"indices\" (a flat array of vertex indices, 3 per "
                       "triangle)");
        else if (!idx->is_array() || idx->empty() || idx->size() % 3 != 0)
            ctx_.error(ip,
                       "expected a non-empty array of vertex indices whose length is a multiple of "
                       "3, found " +
                           json_kind(*idx));
        else {
            Range ir{.min = 0,
                     .max = double(std::max<size_t>(m->positions.size(), 1) - 1),
                     .integer = true};
            for (size_t i = 0; i < idx->size(); ++i)
                m->indices.push_back(
                    uint32_t(read_number(ctx_, (*idx)[i], ip + "/" + std::to_string(i), 0, ir)));
        }
        return MeshShape{std::move(m)};
    }

    JsonContext& ctx_;
    SceneDesc& out_;
    std::map<std::string, uint32_t> names_;
};

}  // namespace

SceneDesc parse_scene(const std::string& text, const std::string& file) {
    JsonContext ctx(text, file);
    SceneDesc desc;
    desc.file = file;
    desc.content_hash = fnv1a64(text);
    if (!file.empty()) desc.input_files.push_back(file);
    SceneParser(ctx, desc).run();
    ctx.throw_if_errors();
    desc.warnings = ctx.warnings();
    return desc;
}

SceneDesc parse_scene_file(const std::string& path) {
    return parse_scene(read_input_file(path, "scene file"), path);
}

}  // namespace ntraycer
