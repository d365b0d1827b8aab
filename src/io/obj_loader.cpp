// OBJ/MTL import on tinyobjloader with triangulation off: planar parallelogram quads become
// Quad primitives, other polygons are fan-triangulated; MTL materials are mapped onto the four
// ntraycer materials. Every index is checked and errors name the OBJ line.
#include <tiny_obj_loader.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "ntraycer/core/error.h"
#include "ntraycer/io/import.h"
#include "ntraycer/io/texture_file.h"

namespace ntraycer {

namespace {

/// Line numbers of the face statements ("f ...") in file order. Also rejects non-finite vertex
/// coordinates, which tinyobjloader would silently read as 0.
std::vector<size_t> face_lines(const std::string& path) {
    std::ifstream in(path);
    std::vector<size_t> lines;
    std::string line;
    for (size_t n = 1; std::getline(in, line); ++n) {
        size_t i = line.find_first_not_of(" \t");
        if (i == std::string::npos || i + 1 >= line.size() ||
            (line[i + 1] != ' ' && line[i + 1] != '\t'))
            continue;
        if (line[i] == 'f') lines.push_back(n);
        if (line[i] == 'v') {
            std::istringstream ls(line.substr(i + 1));
            for (std::string tok; ls >> tok;) {
                std::string t = tok;
                for (auto& c : t) c = char(std::tolower((unsigned char)c));
                if (t.find("nan") != std::string::npos || t.find("inf") != std::string::npos)
                    throw SceneError(path + ":" + std::to_string(n) + ": vertex coordinate \"" +
                                     tok + "\" is not a finite number");
            }
        }
    }
    return lines;
}

class ObjImporter {
public:
    ObjImporter(std::string path, const ImportOptions& opt) : path_(std::move(path)), opt_(opt) {
        out_.report.file = path_;
    }

    ImportedModel run() {
        namespace fs = std::filesystem;
        check_model_file(path_);
        std::error_code size_ec;
        auto size = fs::file_size(path_, size_ec);
        if (!size_ec && double(size) > opt_.max_file_bytes)
            throw SceneError(path_ + ": the file has " + std::to_string(size) +
                             " bytes, more than the memory limit allows (--max-memory)");
        tinyobj::ObjReaderConfig cfg;
        cfg.triangulate = false;
        cfg.vertex_color = false;
        cfg.mtl_search_path = fs::path(path_).parent_path().string();
        tinyobj::ObjReader reader;
        bool ok = reader.ParseFromFile(path_, cfg);
        std::istringstream ws(reader.Warning());
        for (std::string l; std::getline(ws, l);)
            if (!l.empty()) out_.report.warnings.push_back(l);
        if (!ok) {
            std::string e = reader.Error();
            while (!e.empty() && (e.back() == '\n' || e.back() == ' ')) e.pop_back();
            throw SceneError(path_ + ": cannot load OBJ: " + (e.empty() ? "unknown error" : e));
        }
        record_files();
        const auto& attrib = reader.GetAttrib();
        const auto& mats = reader.GetMaterials();
        std::vector<size_t> lines = face_lines(path_);
        size_t nv = attrib.vertices.size() / 3, nn = attrib.normals.size() / 3,
               nt = attrib.texcoords.size() / 2;
        for (float v : attrib.vertices)
            if (!std::isfinite(v))
                throw SceneError(path_ + ": a vertex position is not a finite number (NaN or Inf)");

        size_t face_counter = 0;
        for (const auto& shape : reader.GetShapes()) {
            const auto& mesh = shape.mesh;
            // One MeshData per material within the shape.
            std::map<int, std::shared_ptr<MeshData>> groups;
            std::map<int, bool> group_uses_uv, group_uses_n;
            size_t offset = 0;
            for (size_t f = 0; f < mesh.num_face_vertices.size(); ++f, ++face_counter) {
                size_t n = mesh.num_face_vertices[f];
                std::string where = face_counter < lines.size()
                                        ? std::to_string(lines[face_counter])
                                        : "face " + std::to_string(face_counter + 1);
                if (offset + n > mesh.indices.size())
                    throw SceneError(path_ + ":" + where + ": face has missing indices");
                int mid = f < mesh.material_ids.size() ? mesh.material_ids[f] : -1;
                if (mid >= int(mats.size())) mid = -1;
                Vec3 p[64];
                if (n < 3) {
                    out_.report.warnings.push_back(where + ": face with " + std::to_string(n) +
                                                   " vertices skipped");
                    offset += n;
                    continue;
                }
                bool has_n = true, has_t = true;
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
                    if (k < 64) p[k] = vertex(attrib, ix.vertex_index);
                }
                if (n > 64) {
                    out_.report.warnings.push_back(where + ": polygon with " + std::to_string(n) +
                                                   " vertices skipped (limit 64)");
                    offset += n;
                    continue;
                }
                uint32_t material = material_index(mid, mats);
                if (n == 4 && is_parallelogram(p) && !(has_t && material_has_texture(mid, mats)) &&
                    (!has_n || flat_normals(attrib, mesh, offset, p))) {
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
                uint32_t base = uint32_t(g->positions.size());
                for (size_t k = 0; k < n; ++k) {
                    const auto& ix = mesh.indices[offset + k];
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
                }
                for (size_t k = 2; k < n; ++k)
                    g->indices.insert(g->indices.end(),
                                      {base, base + uint32_t(k - 1), base + uint32_t(k)});
                out_.report.triangles += n - 2;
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
                ObjectDesc o;
                o.pointer = shape.name.empty() ? "shape" : shape.name;
                o.shape = MeshShape{g};
                o.material = material_index(mid, mats);
                out_.objects.push_back(std::move(o));
                out_.report.primitives++;
                out_.report.instances++;
            }
            out_.report.meshes++;
        }
        return std::move(out_);
    }

private:
    static Vec3 vertex(const tinyobj::attrib_t& a, int i) {
        return Vec3(a.vertices[3 * size_t(i)], a.vertices[3 * size_t(i) + 1],
                    a.vertices[3 * size_t(i) + 2]);
    }

    static bool is_parallelogram(const Vec3* p) {
        Vec3 u = p[1] - p[0], v = p[3] - p[0];
        float scale = std::max(glm::length(u), glm::length(v));
        if (!(glm::length(glm::cross(u, v)) > 1e-12f * scale * scale)) return false;
        return glm::length((p[0] + p[2]) - (p[1] + p[3])) <=
               1e-5f * scale;  // planar and opposite sides equal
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

    static bool material_has_texture(int mid, const std::vector<tinyobj::material_t>& mats) {
        return mid >= 0 && !mats[size_t(mid)].diffuse_texname.empty();
    }

    uint32_t material_index(int mid, const std::vector<tinyobj::material_t>& mats) {
        if (auto it = materials_.find(mid); it != materials_.end()) return it->second;
        Material out;
        std::string name, desc;
        if (mid < 0) {
            name = "(default)";
            out = Lambertian{Color(0.6f), -1};
            desc = "lambertian grey 0.6 (no material assigned or .mtl missing)";
        } else {
            const tinyobj::material_t& m = mats[size_t(mid)];
            name = m.name;
            auto c3 = [](const float* v) { return Color(v[0], v[1], v[2]); };
            Color kd = glm::clamp(c3(m.diffuse), Color(0.f), Color(1.f));
            Color ks = glm::clamp(c3(m.specular), Color(0.f), Color(1.f));
            Color ke = glm::max(c3(m.emission), Color(0.f));
            Color tf = c3(m.transmittance);
            int32_t tex = diffuse_texture(m);
            bool dielectric = m.illum == 4 || m.illum == 6 || m.illum == 7 || m.dissolve < 1.f ||
                              max_component(tf) > 0.f;
            if (!is_finite(ke)) ke = Color(0.f);
            if (max_component(ke) > 0.f) {
                out = Emissive{ke, false, kd, tex};
                desc = "emissive (Ke " + format_number(ke.x) + " " + format_number(ke.y) + " " +
                       format_number(ke.z) + ", reflects diffusely with Kd)";
            } else if (dielectric) {
                // tinyobjloader reports a missing Ni as 1, which would make the object vanish.
                float ior = m.ior > 0.f && std::isfinite(m.ior) && m.ior != 1.f ? m.ior : 1.5f;
                out = Dielectric{ior};
                desc = "dielectric (ior " + format_number(ior) + " from Ni; illum " +
                       std::to_string(m.illum) + ", d " + format_number(m.dissolve) +
                       "; Kd and Tf colour ignored)";
            } else if (m.metallic >= 0.5f) {
                float fuzz = std::clamp(m.roughness, 0.f, 1.f);
                out = Metal{kd, fuzz * fuzz, tex};
                desc = "metal (albedo Kd, Pm " + format_number(m.metallic) + ", Pr " +
                       format_number(m.roughness) + " -> fuzz " + format_number(fuzz * fuzz) +
                       " = Pr^2)";
            } else if (m.illum == 3 || m.illum == 5 ||
                       (max_component(ks) > 0.5f && m.shininess >= 200.f)) {
                // Blender writes Ns = 1000 (1 - roughness)^2, so roughness = 1 - sqrt(Ns / 1000).
                float rough = 1.f - std::sqrt(std::clamp(m.shininess, 0.f, 1000.f) / 1000.f);
                // Blender writes a metal's colour to Kd and its specular level to Ks; classic MTL
                // files colour Ks. Use Kd unless it is black.
                bool use_kd = luminance(kd) > 0.01f;
                out = Metal{use_kd ? kd : ks, rough * rough, use_kd ? tex : -1};
                desc = std::string("metal (albedo ") + (use_kd ? "Kd" : "Ks") + ", illum " +
                       std::to_string(m.illum) + ", Ns " + format_number(m.shininess) +
                       " -> roughness " + format_number(rough) + " = 1 - sqrt(Ns/1000) -> fuzz " +
                       format_number(rough * rough) + ")";
            } else {
                out = Lambertian{kd, tex};
                desc = "lambertian (albedo Kd" +
                       std::string(tex >= 0 ? ", map_Kd multiplies it" : "") + ")";
                if (max_component(ks) > 0.f) desc += ", specular Ks ignored";
            }
            if (!m.bump_texname.empty() || !m.normal_texname.empty())
                desc += ", bump/normal map ignored";
        }
        out_.report.materials.push_back(name + " -> " + desc);
        uint32_t id = uint32_t(out_.materials.size());
        out_.materials.push_back({name, path_, out});
        materials_[mid] = id;
        return id;
    }

    /// The .obj and the .mtl files its mtllib statements name (those that exist).
    void record_files() {
        namespace fs = std::filesystem;
        out_.report.files.push_back(path_);
        std::ifstream in(path_);
        for (std::string line; std::getline(in, line);) {
            if (line.rfind("mtllib", 0) != 0) continue;
            std::istringstream ls(line.substr(6));
            for (std::string name; ls >> name;) {
                fs::path p = fs::path(path_).parent_path() / name;
                std::error_code ec;
                if (fs::is_regular_file(p, ec)) out_.report.files.push_back(p.string());
            }
        }
    }

    int32_t diffuse_texture(const tinyobj::material_t& m) {
        if (m.diffuse_texname.empty()) return -1;
        std::filesystem::path p = std::filesystem::path(path_).parent_path() / m.diffuse_texname;
        out_.report.files.push_back(p.string());
        try {
            out_.textures.push_back(
                std::make_shared<const Texture>(load_texture_file(p.string(), true)));
            return int32_t(out_.textures.size() - 1);
        } catch (const IoError& e) {
            out_.report.warnings.push_back(m.name + ": map_Kd texture " + p.string() +
                                           " could not be read; ignored");
            return -1;
        }
    }

    std::string path_;
    ImportOptions opt_;
    ImportedModel out_;
    std::map<int, uint32_t> materials_;
};

}  // namespace

ImportedModel load_obj(const std::string& path, const ImportOptions& opt) {
    return ObjImporter(path, opt).run();
}

}  // namespace ntraycer
