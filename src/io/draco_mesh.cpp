#include "ntraycer/io/draco_mesh.h"

#include <draco/compression/decode.h>

#include <cmath>

namespace ntraycer {

namespace {

/// Reads every point of attribute `id` as N floats (dequantized by Draco where it quantized).
template <int N>
std::string read_attribute(const draco::Mesh& mesh, int id, const char* name,
                           std::vector<glm::vec<N, float>>& out) {
    const draco::PointAttribute* a = mesh.GetAttributeByUniqueId(uint32_t(id));
    if (!a) return std::string(name) + ": Draco attribute " + std::to_string(id) + " is missing";
    if (a->num_components() < (N == 4 && std::string(name) == "COLOR_0" ? 3 : N))
        return std::string(name) + ": Draco attribute " + std::to_string(id) + " has " +
               std::to_string(a->num_components()) + " components, expected " + std::to_string(N);
    out.assign(mesh.num_points(), glm::vec<N, float>(1.f));
    float v[4] = {1.f, 1.f, 1.f, 1.f};
    for (draco::PointIndex p(0); p < mesh.num_points(); ++p) {
        const int comps = std::min<int>(N, a->num_components());
        if (!a->ConvertValue<float>(a->mapped_index(p), int8_t(comps), v))
            return std::string(name) + ": Draco attribute " + std::to_string(id) +
                   " cannot be read as numbers";
        for (int k = 0; k < comps; ++k) {
            if (!std::isfinite(v[k]))
                return std::string(name) + ": point " + std::to_string(p.value()) +
                       " is not a finite number";
            out[p.value()][k] = v[k];
        }
    }
    return "";
}

}  // namespace

std::string decode_draco_mesh(const unsigned char* data, size_t size,
                              const std::map<std::string, int>& attributes, double max_bytes,
                              MeshData& out) {
    draco::DecoderBuffer buffer;
    buffer.Init(reinterpret_cast<const char*>(data), size);
    draco::Decoder decoder;
    auto decoded = decoder.DecodeMeshFromBuffer(&buffer);
    if (!decoded.ok())
        return "the Draco data does not decode (" + decoded.status().error_msg_string() + ")";
    const std::unique_ptr<draco::Mesh> mesh = std::move(decoded).value();
    const double bytes = double(mesh->num_points()) * (3 + 3 + 2 + 2 + 4 + 4) * sizeof(float) +
                         double(mesh->num_faces()) * 3 * sizeof(uint32_t);
    if (bytes > max_bytes)
        return "the decoded mesh (" + std::to_string(mesh->num_points()) + " points, " +
               std::to_string(mesh->num_faces()) + " triangles) is more than the memory limit " +
               "allows (--max-memory)";
    auto pos = attributes.find("POSITION");
    if (pos == attributes.end()) return "the extension names no POSITION attribute";
    std::string err = read_attribute<3>(*mesh, pos->second, "POSITION", out.positions);
    auto optional = [&](const char* name, auto& dst) {
        auto it = attributes.find(name);
        if (err.empty() && it != attributes.end())
            err = read_attribute(*mesh, it->second, name, dst);
    };
    optional("NORMAL", out.normals);
    optional("TEXCOORD_0", out.uvs);
    optional("TEXCOORD_1", out.uvs1);
    optional("TANGENT", out.tangents);
    optional("COLOR_0", out.colors);
    if (!err.empty()) return err;
    out.indices.resize(size_t(mesh->num_faces()) * 3);
    for (draco::FaceIndex f(0); f < mesh->num_faces(); ++f)
        for (int k = 0; k < 3; ++k) {
            const uint32_t i = mesh->face(f)[k].value();
            if (i >= mesh->num_points())
                return "face " + std::to_string(f.value()) + " names point " + std::to_string(i) +
                       " of " + std::to_string(mesh->num_points());
            out.indices[size_t(f.value()) * 3 + size_t(k)] = i;
        }
    return "";
}

}  // namespace ntraycer
