#include "ntraycer/io/tangents.h"

#include <cmath>
#include <map>

namespace ntraycer {

namespace {

/// Any unit vector perpendicular to n.
Vec3 perpendicular(const Vec3& n) {
    const Vec3 a = std::abs(n.x) < 0.9f ? Vec3(1.f, 0.f, 0.f) : Vec3(0.f, 1.f, 0.f);
    return glm::normalize(glm::cross(n, a));
}

}  // namespace

void generate_tangents(MeshData& m, int texcoord) {
    const std::vector<Vec2>& uv = texcoord == 1 ? m.uvs1 : m.uvs;
    const size_t nv = m.positions.size(), nf = m.indices.size() / 3;
    if (m.normals.size() != nv || uv.size() != nv) return;
    // Per vertex and handedness (0: w = +1, 1: w = -1), the angle-weighted sum of tangents.
    std::vector<Vec3> sum[2] = {std::vector<Vec3>(nv, Vec3(0.f)), std::vector<Vec3>(nv, Vec3(0.f))};
    std::vector<uint8_t> seen(nv, 0);  // bit h: some triangle of handedness h uses the vertex
    std::vector<uint8_t> face_hand(nf, 0);
    for (size_t f = 0; f < nf; ++f) {
        const uint32_t i[3] = {m.indices[3 * f], m.indices[3 * f + 1], m.indices[3 * f + 2]};
        const Vec3 e1 = m.positions[i[1]] - m.positions[i[0]],
                   e2 = m.positions[i[2]] - m.positions[i[0]];
        const Vec2 d1 = uv[i[1]] - uv[i[0]], d2 = uv[i[2]] - uv[i[0]];
        const float r = d1.x * d2.y - d2.x * d1.y;
        if (!(std::abs(r) > 0.f) || !std::isfinite(r)) continue;  // degenerate texture coordinates
        const Vec3 t = (e1 * d2.y - e2 * d1.y) / r;               // dp/du
        const Vec3 b = (e2 * d1.x - e1 * d2.x) / r;               // dp/dv
        // The triangle's handedness, from its own normal: the texture's up is -dp/dv, and w is
        // the sign that makes cross(n, t) * w point there.
        const uint8_t hand = glm::dot(glm::cross(glm::cross(e1, e2), t), -b) < 0.f ? 1 : 0;
        face_hand[f] = hand;
        for (int k = 0; k < 3; ++k) {
            const uint32_t v = i[k];
            const Vec3 n = glm::normalize(m.normals[v]);
            Vec3 tp = t - n * glm::dot(n, t);
            const float len = glm::length(tp);
            if (!(len > 0.f) || !std::isfinite(len)) continue;
            // the triangle's angle at this corner
            const Vec3 a = m.positions[i[(k + 1) % 3]] - m.positions[v],
                       c = m.positions[i[(k + 2) % 3]] - m.positions[v];
            const float la = glm::length(a), lc = glm::length(c);
            if (!(la > 0.f && lc > 0.f)) continue;
            const float angle = std::acos(std::clamp(glm::dot(a, c) / (la * lc), -1.f, 1.f));
            sum[hand][v] += tp * (angle / len);
            seen[v] |= uint8_t(1u << hand);
        }
    }
    // A vertex used by both handednesses: the second gets a copy of the vertex.
    std::vector<uint32_t> twin(nv, 0);
    auto copy_vertex = [&](uint32_t v) {
        const uint32_t c = uint32_t(m.positions.size());
        m.positions.push_back(m.positions[v]);
        m.normals.push_back(m.normals[v]);
        if (!m.uvs.empty()) m.uvs.push_back(m.uvs[v]);
        if (!m.uvs1.empty()) m.uvs1.push_back(m.uvs1[v]);
        if (!m.colors.empty()) m.colors.push_back(m.colors[v]);
        return c;
    };
    for (uint32_t v = 0; v < nv; ++v)
        if (seen[v] == 3) twin[v] = copy_vertex(v);
    m.tangents.assign(m.positions.size(), Vec4(0.f));
    auto finish = [&](uint32_t at, uint32_t v, uint8_t hand) {
        const Vec3 n = glm::normalize(m.normals[v]);
        Vec3 t = sum[hand][v];
        t -= n * glm::dot(n, t);
        const float len = glm::length(t);
        t = len > 0.f && std::isfinite(len) ? t / len : perpendicular(n);
        m.tangents[at] = Vec4(t, hand ? -1.f : 1.f);
    };
    for (uint32_t v = 0; v < nv; ++v) {
        if (seen[v] == 3) {
            finish(v, v, 0);
            finish(twin[v], v, 1);
        } else {
            finish(v, v, seen[v] == 2 ? 1 : 0);
        }
    }
    // Triangles of the second handedness at a split vertex use its copy.
    for (size_t f = 0; f < nf; ++f)
        if (face_hand[f] == 1)
            for (int k = 0; k < 3; ++k) {
                uint32_t& v = m.indices[3 * f + size_t(k)];
                if (v < nv && seen[v] == 3) v = twin[v];
            }
}

}  // namespace ntraycer
