// OBJ/MTL import on tinyobjloader with triangulation off: planar parallelogram quads become
// Quad primitives, other polygons of any size are triangulated (fanned when convex, else
// ear-clipped); MTL materials map onto the pbr material the way Blender's OBJ importer maps
// them onto its Principled BSDF (docs/import.md has the table), or onto one of the four simple
// materials where that is exactly the same. Every index is checked and errors name the line.
#include <tiny_obj_loader.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>

#include "ntraycer/core/error.h"
#include "ntraycer/io/import.h"
#include "ntraycer/io/input_file.h"
#include "ntraycer/io/material_mapping.h"
#include "ntraycer/io/polygon.h"
#include "ntraycer/io/tangents.h"
#include "ntraycer/io/texture_file.h"

namespace ntraycer {

namespace {

/// What a first pass over the .obj finds that tinyobjloader does not say: the line of every
/// face statement, and whether vertices carry colours (`v x y z r g b`). Also rejects
/// non-finite vertex coordinates, which tinyobjloader would silently read as 0.
struct ObjScan {
    std::vector<size_t> face_lines;
    bool vertex_colors = false;
};

ObjScan scan_obj(const std::string& path, const std::string& text) {
    std::istringstream in(text);
    ObjScan scan;
    std::string line;
    for (size_t n = 1; std::getline(in, line); ++n) {
        size_t i = line.find_first_not_of(" \t");
        if (i == std::string::npos || i + 1 >= line.size() ||
            (line[i + 1] != ' ' && line[i + 1] != '\t'))
            continue;
        if (line[i] == 'f') scan.face_lines.push_back(n);
        if (line[i] == 'v') {
            std::istringstream ls(line.substr(i + 1));
            int numbers = 0;
            for (std::string tok; ls >> tok; ++numbers) {
                std::string t = tok;
                for (auto& c : t) c = char(std::tolower((unsigned char)c));
                if (t.find("nan") != std::string::npos || t.find("inf") != std::string::npos)
                    throw SceneError(path + ":" + std::to_string(n) + ": vertex coordinate \"" +
                                     tok + "\" is not a finite number");
            }
            scan.vertex_colors = scan.vertex_colors || numbers >= 6;
        }
    }
    return scan;
}

std::string trim(const std::string& s) {
    const size_t b = s.find_first_not_of(" \t\r"), e = s.find_last_not_of(" \t\r");
    return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
}

/// The keywords each material of an .mtl file states (tinyobjloader fills defaults for the
/// others, and an absent value means something else than its default: Blender's importer
/// reads an absent Ns as roughness 0 with illum 2, 1 otherwise), and whether Blender wrote it.
struct MtlScan {
    std::map<std::string, std::set<std::string>> keys;  ///< per material name
    bool blender = false;                               ///< "# Blender ... MTL File" header
};

void scan_mtl(const std::string& text, MtlScan& out) {
    std::istringstream in(text);
    std::string current;
    for (std::string line; std::getline(in, line);) {
        const std::string t = trim(line);
        if (t.rfind("# Blender", 0) == 0 && t.find("MTL File") != std::string::npos)
            out.blender = true;
        if (t.empty() || t[0] == '#') continue;
        std::istringstream ls(t);
        std::string key;
        ls >> key;
        if (key == "newmtl") {
            std::string rest;
            std::getline(ls, rest);
            current = trim(rest);
            out.keys[current];
        } else if (!current.empty()) {
            out.keys[current].insert(key);
        }
    }
}

bool is_parallelogram(const Vec3* p) {
    Vec3 u = p[1] - p[0], v = p[3] - p[0];
    float scale = std::max(glm::length(u), glm::length(v));
    if (!(glm::length(glm::cross(u, v)) > 1e-12f * scale * scale)) return false;
    return glm::length((p[0] + p[2]) - (p[1] + p[3])) <= 1e-5f * scale;  // opposite sides equal
}

class ObjImporter {
public:
    ObjImporter(std::string path, const ImportOptions& opt) : path_(std::move(path)), opt_(opt) {
        out_.report.file = path_;
    }

    ImportedModel run() {
        namespace fs = std::filesystem;
        const std::string obj_text = read_input_file(path_, "OBJ file", opt_.max_file_bytes);
        const ObjScan scan = scan_obj(path_, obj_text);
        tinyobj::ObjReaderConfig cfg;
        cfg.triangulate = false;
        cfg.vertex_color = scan.vertex_colors;
        cfg.mtl_search_path = fs::path(path_).parent_path().string();
        // The .obj, and its .mtl files as one text with each material's name trimmed (Cinema
        // 4D writes "newmtl  Ground", which "usemtl Ground" names).
        const std::string mtl_text = read_mtl_files(obj_text);
        tinyobj::ObjReader reader;
        bool ok = reader.ParseFromString(obj_text, mtl_text, cfg);
        std::istringstream ws(reader.Warning());
        for (std::string l; std::getline(ws, l);)
            if (!l.empty() && l.rfind("Material stream in error state", 0) != 0)
                out_.report.warnings.push_back(l);
        if (!ok) {
            std::string e = reader.Error();
            while (!e.empty() && (e.back() == '\n' || e.back() == ' ')) e.pop_back();
            throw SceneError(path_ + ": cannot load OBJ: " + (e.empty() ? "unknown error" : e));
        }
        const auto& attrib = reader.GetAttrib();
        const auto& mats = reader.GetMaterials();
        const size_t nv = attrib.vertices.size() / 3, nn = attrib.normals.size() / 3,
                     nt = attrib.texcoords.size() / 2;
        const bool colors = scan.vertex_colors && attrib.colors.size() == attrib.vertices.size();
        for (float v : attrib.vertices)
            if (!std::isfinite(v))
                throw SceneError(path_ + ": a vertex position is not a finite number (NaN or Inf)");
        if (colors)
            out_.report.features.push_back(
                "vertex colours (v x y z r g b): honoured, read as sRGB, multiplying the base "
                "colour");

        size_t face_counter = 0, polygons = 0, unclipped = 0;
        std::string first_unclipped;
        std::vector<Vec3> p;
        std::vector<uint32_t> tri;
        for (const auto& shape : reader.GetShapes()) {
            const auto& mesh = shape.mesh;
            // One MeshData per material within the shape.
            std::map<int, std::shared_ptr<MeshData>> groups;
            std::map<int, bool> group_uses_uv, group_uses_n;
            size_t offset = 0;
            for (size_t f = 0; f < mesh.num_face_vertices.size(); ++f, ++face_counter) {
                const size_t n = mesh.num_face_vertices[f];
                std::string where = face_counter < scan.face_lines.size()
                                        ? std::to_string(scan.face_lines[face_counter])
                                        : "face " + std::to_string(face_counter + 1);
                if (offset + n > mesh.indices.size())
                    throw SceneError(path_ + ":" + where + ": face has missing indices");
                int mid = f < mesh.material_ids.size() ? mesh.material_ids[f] : -1;
                if (mid >= int(mats.size())) mid = -1;
                if (n < 3) {
                    out_.report.warnings.push_back(where + ": face with " + std::to_string(n) +
                                                   " vertices skipped");
                    offset += n;
                    continue;
                }
                bool has_n = true, has_t = true;
                p.resize(n);
                for (size_t k = 0; k < n; ++k) {
                    const auto& ix = mesh.indices[offset + k];
                    if (ix.vertex_index < 0 || size_t(ix.vertex_index) >= nv)
                        throw SceneError(path_ + ":" + where + ": face references vertex " +
                                         std::to_string(ix.vertex_index + 1) +
                                         ", but the file has " + std::to_string(nv) + " vertices");
                    if (ix.normal_index >= 0 && size_t(ix.normal_index) >= nn)
                        throw SceneError(path_ + ":" + where + ": face references normal " +
                                         std::to_string(ix.normal_index + 1) +
                                         ", but the file has " + std::to_string(nn));
                    if (ix.texcoord_index >= 0 && size_t(ix.texcoord_index) >= nt)
                        throw SceneError(path_ + ":" + where +
                                         ": face references texture coordinate " +
                                         std::to_string(ix.texcoord_index + 1) +
                                         ", but the file has " + std::to_string(nt));
                    has_n = has_n && ix.normal_index >= 0;
                    has_t = has_t && ix.texcoord_index >= 0;
                    p[k] = vertex(attrib, ix.vertex_index);
                }
                uint32_t material = material_index(mid, mats);
                // A flat parallelogram whose (u, v) the quad's own parameters can stand for.
                if (n == 4 && !colors && is_parallelogram(p.data()) &&
                    !(has_t && material_textured_[material]) &&
                    (!has_n || flat_normals(attrib, mesh, offset, p.data()))) {
                    ObjectDesc o;
                    o.pointer = where;
                    o.shape = QuadShape{p[0], p[1] - p[0], p[3] - p[0]};
                    o.material = material;
                    out_.objects.push_back(std::move(o));
                    out_.report.quads++;
                    offset += n;
                    continue;
                }
                auto& g = groups[mid];
                if (!g) {
                    g = std::make_shared<MeshData>();
                    group_uses_n[mid] = has_n;
                    group_uses_uv[mid] = has_t;
                }
                group_uses_n[mid] = group_uses_n[mid] && has_n;
                group_uses_uv[mid] = group_uses_uv[mid] && has_t;
                const uint32_t base = uint32_t(g->positions.size());
                for (size_t k = 0; k < n; ++k) {
                    const auto& ix = mesh.indices[offset + k];
                    const size_t vi = size_t(ix.vertex_index);
                    g->positions.push_back(p[k]);
                    g->normals.push_back(ix.normal_index >= 0
                                             ? Vec3(attrib.normals[3 * size_t(ix.normal_index)],
                                                    attrib.normals[3 * size_t(ix.normal_index) + 1],
                                                    attrib.normals[3 * size_t(ix.normal_index) + 2])
                                             : Vec3(0.f));
                    // OBJ's v grows upward; ntraycer (like glTF) samples images with v downward.
                    g->uvs.push_back(
                        ix.texcoord_index >= 0
                            ? Vec2(attrib.texcoords[2 * size_t(ix.texcoord_index)],
                                   1.f - attrib.texcoords[2 * size_t(ix.texcoord_index) + 1])
                            : Vec2(0.f));
                    if (colors) {
                        Vec4 c(1.f);
                        for (int ch = 0; ch < 3; ++ch)
                            c[ch] = srgb_to_linear(
                                std::clamp(float(attrib.colors[3 * vi + size_t(ch)]), 0.f, 1.f));
                        g->colors.push_back(c);
                    }
                }
                tri.clear();
                if (!triangulate_polygon(p, tri)) {
                    if (unclipped++ == 0) first_unclipped = where;
                }
                for (uint32_t idx : tri) g->indices.push_back(base + idx);
                polygons += n > 4;
                out_.report.triangles += tri.size() / 3;
                offset += n;
            }
            for (auto& [mid, g] : groups) {
                if (!group_uses_n[mid]) g->normals.clear();
                if (!group_uses_uv[mid]) g->uvs.clear();
                for (const Vec3& nrm : g->normals)
                    if (!is_finite(nrm)) {
                        g->normals.clear();
                        out_.report.warnings.push_back(shape.name +
                                                       ": non-finite vertex normals ignored");
                        break;
                    }
                const uint32_t material = material_index(mid, mats);
                if (material_normal_mapped_[material]) {
                    if (g->uvs.empty() || g->normals.empty())
                        out_.report.warnings.push_back(
                            (shape.name.empty() ? std::string("a shape") : shape.name) +
                            ": its material's normal map is ignored (the faces lack texture "
                            "coordinates or normals)");
                    else
                        generate_tangents(*g, 0);
                }
                ObjectDesc o;
                o.pointer = shape.name.empty() ? "shape" : shape.name;
                o.shape = MeshShape{g};
                o.material = material;
                out_.objects.push_back(std::move(o));
                out_.report.primitives++;
                out_.report.instances++;
            }
            out_.report.meshes++;
        }
        if (polygons)
            out_.report.features.push_back("polygons of more than four vertices (" +
                                           std::to_string(polygons) + "): honoured, triangulated");
        if (unclipped)
            out_.report.warnings.push_back(
                std::to_string(unclipped) +
                " polygon(s) self-intersecting, degenerate or too large to ear-clip, fanned "
                "instead (the first at line " +
                first_unclipped + ")");
        return std::move(out_);
    }

private:
    static Vec3 vertex(const tinyobj::attrib_t& a, int i) {
        return Vec3(a.vertices[3 * size_t(i)], a.vertices[3 * size_t(i) + 1],
                    a.vertices[3 * size_t(i) + 2]);
    }

    bool flat_normals(const tinyobj::attrib_t& a, const tinyobj::mesh_t& m, size_t offset,
                      const Vec3* p) const {
        Vec3 fn = glm::normalize(glm::cross(p[1] - p[0], p[3] - p[0]));
        for (size_t k = 0; k < 4; ++k) {
            int ni = m.indices[offset + k].normal_index;
            Vec3 n(a.normals[3 * size_t(ni)], a.normals[3 * size_t(ni) + 1],
                   a.normals[3 * size_t(ni) + 2]);
            float len = glm::length(n);
            if (!(len > 0.f) || glm::dot(n / len, fn) < 0.9999f) return false;
        }
        return true;
    }

    /// Maps MTL material `mid` (-1: none) as Blender's OBJ importer does (docs/import.md):
    /// base colour Kd, specular mean(Ks) (F0 = 0.08 x it), roughness 1 - sqrt(Ns / 1000),
    /// alpha d (blended), emission Ke, ior Ni; metallic Pm, or in a file Blender wrote (where
    /// Ka holds it) mean(Ka) for the reflecting illum modes 3 to 9; the texture maps.
    uint32_t material_index(int mid, const std::vector<tinyobj::material_t>& mats) {
        if (auto it = materials_.find(mid); it != materials_.end()) return it->second;
        Pbr pbr;
        pbr.metallic = 0.f;  // (the pbr material's default is glTF's, 1)
        PbrTextures tx;
        std::string name;
        std::vector<std::string> notes;
        if (mid < 0) {
            name = "(default)";
            pbr.base_color = Color(0.6f);
            pbr.specular = 0.f;
            notes.push_back("no material assigned or .mtl missing: grey 0.6");
        } else {
            const tinyobj::material_t& m = mats[size_t(mid)];
            name = m.name;
            const std::set<std::string>& has = mtl_.keys[trim(m.name)];
            auto c3 = [](const float* v) { return Color(v[0], v[1], v[2]); };
            auto finite = [](Color c) { return is_finite(c) ? c : Color(0.f); };
            const int illum = has.count("illum") ? m.illum : -1;
            const bool highlight = illum == 2;
            pbr.base_color =
                has.count("Kd") ? glm::clamp(finite(c3(m.diffuse)), 0.f, 1.f) : Color(0.8f);
            // Specular: Principled's "Specular" s is F0 = 0.08 s; the pbr material's is F0 =
            // ((ior - 1) / (ior + 1))^2 x specular colour = 0.04 x 2 s at ior 1.5.
            const Color ks = glm::clamp(finite(c3(m.specular)), 0.f, 1.f);
            const float s = has.count("Ks") ? (ks.x + ks.y + ks.z) / 3.f : highlight ? 1.f : 0.f;
            pbr.ior = 1.5f;
            pbr.specular = 1.f;
            pbr.specular_color = Color(2.f * s);
            pbr.roughness = has.count("Ns")
                                ? 1.f - std::sqrt(std::clamp(m.shininess, 0.f, 1000.f) / 1000.f)
                            : highlight ? 0.f
                                        : 1.f;
            if (has.count("Pr")) pbr.roughness = std::clamp(m.roughness, 0.f, 1.f);
            const bool reflecting = illum >= 3 && illum <= 9;
            if (has.count("Pm")) {
                pbr.metallic = std::clamp(m.metallic, 0.f, 1.f);
            } else if (mtl_.blender && reflecting && has.count("Ka")) {
                const Color ka = glm::clamp(finite(c3(m.ambient)), 0.f, 1.f);
                pbr.metallic = (ka.x + ka.y + ka.z) / 3.f;
                notes.push_back("metallic mean(Ka) " + format_number(pbr.metallic) + " (illum " +
                                std::to_string(illum) + ", as Blender writes it)");
            } else if (reflecting && has.count("Ka")) {
                notes.push_back("Ka not read as metallic (only in files Blender wrote)");
            }
            if (has.count("d") || has.count("Tr")) {
                pbr.alpha = std::clamp(std::isfinite(m.dissolve) ? m.dissolve : 1.f, 0.f, 1.f);
                if (pbr.alpha < 1.f) pbr.alpha_mode = AlphaMode::Blend;
            }
            if (illum == 4 || illum == 6 || illum == 7 || illum == 9)
                notes.push_back(std::string("illum ") + std::to_string(illum) +
                                (pbr.alpha < 1.f ? ": transparent by d, blended"
                                                 : ": opaque (the file gives no transparency)"));
            if (has.count("Tf")) notes.push_back("Tf ignored (as Blender ignores it)");
            if (has.count("Ni"))
                notes.push_back(
                    "Ni not needed (an opaque surface's reflectance is Ks's, as in "
                    "Blender)");
            if (has.count("Ke")) pbr.emissive = glm::max(finite(c3(m.emission)), Color(0.f));
            // Texture maps.
            auto linear = [&](const std::string& file, const tinyobj::texture_option_t& o,
                              const char* what,
                              bool srgb) { return bind(file, o, what, srgb, m.name); };
            tx.base_color = linear(m.diffuse_texname, m.diffuse_texopt, "map_Kd", true);
            tx.specular_color = linear(m.specular_texname, m.specular_texopt, "map_Ks", true);
            tx.roughness = !m.roughness_texname.empty()
                               ? linear(m.roughness_texname, m.roughness_texopt, "map_Pr", false)
                               : linear(m.specular_highlight_texname, m.specular_highlight_texopt,
                                        "map_Ns", false);
            if (tx.roughness.bound()) pbr.roughness = 1.f;
            tx.metallic = linear(m.metallic_texname, m.metallic_texopt, "map_Pm", false);
            if (tx.metallic.bound() && !has.count("Pm")) pbr.metallic = 1.f;
            tx.alpha = linear(m.alpha_texname, m.alpha_texopt, "map_d", false);
            if (tx.alpha.bound()) pbr.alpha_mode = AlphaMode::Blend;
            tx.emissive = linear(m.emissive_texname, m.emissive_texopt, "map_Ke", true);
            if (tx.emissive.bound()) pbr.emissive = Color(1.f);  // the map is the colour
            const bool norm = !m.normal_texname.empty();
            tx.normal = norm ? linear(m.normal_texname, m.normal_texopt, "norm", false)
                             : linear(m.bump_texname, m.bump_texopt, "map_Bump", false);
            if (tx.normal.bound()) {
                const float bm =
                    norm ? m.normal_texopt.bump_multiplier : m.bump_texopt.bump_multiplier;
                tx.normal.scale = std::isfinite(bm) ? std::max(bm, 0.f) : 1.f;
                notes.push_back(std::string(norm ? "norm" : "map_Bump") +
                                " read as a tangent-space normal map (as Blender reads it)");
            }
            if (!m.displacement_texname.empty()) notes.push_back("disp ignored");
            if (!m.reflection_texname.empty()) notes.push_back("refl ignored");
            if (!m.ambient_texname.empty()) notes.push_back("map_Ka ignored");
        }
        MappedMaterial mapped = simplest_material(pbr, tx, out_.pbr_textures);
        for (const auto& n : notes) mapped.description += ", " + n;
        out_.report.materials.push_back(name + " -> " + mapped.description);
        const uint32_t id = uint32_t(out_.materials.size());
        out_.materials.push_back({name, path_, mapped.material});
        material_textured_.push_back(mapped.textured);
        material_normal_mapped_.push_back(tx.normal.bound() &&
                                          std::holds_alternative<Pbr>(mapped.material));
        materials_[mid] = id;
        return id;
    }

    /// A texture map of an MTL material as a binding: the file found (a Windows `\` read as a
    /// folder separator; relative to the .mtl, else its bare name there), decoded once, its
    /// -s and -o options as the transform, -clamp as its wrap mode. Unbound (warned) where
    /// the file is missing or unreadable.
    TextureBinding bind(const std::string& file, const tinyobj::texture_option_t& o,
                        const char* what, bool srgb, const std::string& material) {
        TextureBinding b;
        if (file.empty()) return b;
        namespace fs = std::filesystem;
        std::string rel = file;
        std::replace(rel.begin(), rel.end(), '\\', '/');
        const fs::path dir = fs::path(path_).parent_path();
        fs::path found;
        std::error_code ec;
        for (const fs::path& c : {dir / rel, dir / fs::path(rel).filename()})
            if (fs::is_regular_file(c, ec)) {
                found = c;
                break;
            }
        if (found.empty()) {
            out_.report.warnings.push_back(material + ": " + what + " texture \"" + file +
                                           "\" not found; the material renders without it");
            return b;
        }
        const auto key = std::make_pair(found.string(), srgb);
        auto it = textures_.find(key);
        if (it == textures_.end()) {
            int32_t index = -1;
            try {
                Texture t = load_texture_file(found.string(), srgb);
                if (o.clamp) t.wrap_s = t.wrap_t = Wrap::Clamp;
                index = int32_t(out_.textures.size());
                out_.textures.push_back(std::make_shared<const Texture>(std::move(t)));
                out_.report.files.push_back(found.string());
            } catch (const std::runtime_error&) {
                out_.report.warnings.push_back(material + ": " + what + " texture " +
                                               found.string() +
                                               " could not be read; the material renders "
                                               "without it");
            }
            it = textures_.emplace(key, index).first;
        }
        b.texture = it->second;
        if (!b.bound()) return b;
        // -s and -o in OBJ's (u, v), v up: v' = s v + o; stored coordinates are (u, 1 - v).
        const float su = o.scale[0], sv = o.scale[1], ou = o.origin_offset[0],
                    ov = o.origin_offset[1];
        if (std::isfinite(su + sv + ou + ov) &&
            (su != 1.f || sv != 1.f || ou != 0.f || ov != 0.f)) {
            b.transformed = true;
            const float m[6] = {su, 0.f, ou, 0.f, sv, 1.f - sv - ov};
            std::copy(m, m + 6, b.m);
        }
        return b;
    }

    /// The .mtl files the mtllib statements name, read (each once, in order) into one text
    /// whose newmtl names are trimmed; records them and what they state (scan_mtl), and warns
    /// of those that are missing.
    std::string read_mtl_files(const std::string& obj_text) {
        namespace fs = std::filesystem;
        out_.report.files.push_back(path_);
        std::istringstream in(obj_text);
        std::set<std::string> seen;
        std::string text;
        for (std::string line; std::getline(in, line);) {
            const std::string t = trim(line);
            if (t.rfind("mtllib", 0) != 0 || t.size() < 7 || (t[6] != ' ' && t[6] != '\t'))
                continue;
            std::istringstream ls(t.substr(6));
            for (std::string name; ls >> name;) {
                std::replace(name.begin(), name.end(), '\\', '/');
                const fs::path p = fs::path(path_).parent_path() / name;
                if (!seen.insert(p.string()).second) continue;
                std::error_code ec;
                if (!fs::exists(fs::symlink_status(p, ec))) {
                    out_.report.warnings.push_back("mtllib " + name +
                                                   ": not found; its materials are grey");
                    continue;
                }
                const std::string mtl = read_input_file(
                    p.string(), "MTL library (mtllib " + name + " in " + path_ + ")",
                    opt_.max_file_bytes);
                out_.report.files.push_back(p.string());
                scan_mtl(mtl, mtl_);
                std::istringstream mf(mtl);
                for (std::string ml; std::getline(mf, ml);) {
                    const std::string mt = trim(ml);
                    if (mt.rfind("newmtl", 0) == 0 && mt.size() > 6 &&
                        (mt[6] == ' ' || mt[6] == '\t'))
                        text += "newmtl " + trim(mt.substr(6)) + "\n";
                    else
                        text += ml + "\n";
                }
            }
        }
        return text;
    }

    std::string path_;
    ImportOptions opt_;
    ImportedModel out_;
    MtlScan mtl_;
    std::map<int, uint32_t> materials_;
    std::vector<bool> material_textured_;       ///< per imported material: some texture
    std::vector<bool> material_normal_mapped_;  ///< per imported material: a normal map
    std::map<std::pair<std::string, bool>, int32_t> textures_;  ///< (file, sRGB) -> index
};

}  // namespace

ImportedModel load_obj(const std::string& path, const ImportOptions& opt) {
    return ObjImporter(path, opt).run();
}

}  // namespace ntraycer
