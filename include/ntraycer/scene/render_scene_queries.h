#pragma once
/// Definitions of RenderScene's per-ray queries (surface points, materials, light sampling),
/// inline so that a kernel compiled for another instruction set (renderer.cpp's AVX2 tile
/// kernel) inlines them instead of calling the baseline copies. Included by render_scene.h only.
#include <algorithm>
#include <cmath>

namespace ntraycer {

inline SurfacePoint RenderScene::surface(const Hit& hit, const Ray& ray) const {
    SurfacePoint sp;
    uint32_t i = hit.prim.index();
    // Triangles and quads: the point at the hit's (u, v), its error bound, the flat normal.
    auto planar = [&](const auto& prim) {
        sp.p = prim.point(hit.u, hit.v);
        sp.err = prim.point_error(hit.u, hit.v);
        sp.ng = prim.normal();
        sp.ns = sp.ng;
        sp.uv = Vec2(hit.u, hit.v);
        sp.material = prim.material;
        sp.light = prim.light;
    };
    switch (hit.prim.kind()) {
        case PrimKind::Triangle: {
            const Triangle t = triangle(i);
            planar(t);
            if (t.shading >= 0) {
                const TriangleShading& sh = tri_shading[size_t(t.shading)];
                float b0 = 1.f - hit.u - hit.v;
                if (sh.has_normals) {
                    Vec3 n = b0 * sh.n[0] + hit.u * sh.n[1] + hit.v * sh.n[2];
                    float len = glm::length(n);
                    // The shading normal is put on the geometric normal's side: the geometric
                    // normal alone decides front and back.
                    if (len > 0.f && std::isfinite(len))
                        sp.ns = (glm::dot(n, sp.ng) < 0.f ? -n : n) / len;
                }
                if (sh.has_uvs) sp.uv = b0 * sh.uv[0] + hit.u * sh.uv[1] + hit.v * sh.uv[2];
            }
            break;
        }
        case PrimKind::Quad:
            planar(quads[i]);
            break;
        case PrimKind::Sphere: {
            const Sphere& s = spheres[i];
            sp.p = s.surface_point(ray.at(hit.t));
            sp.err = s.point_error(sp.p);
            sp.ng = (sp.p - s.center) / s.radius;
            sp.ns = sp.ng;
            sp.sphere_uv = true;  // uv on demand (texture_uv)
            sp.material = s.material;
            sp.light = s.light;
            break;
        }
    }
    return sp;
}

inline Vec2 RenderScene::texture_uv(const SurfacePoint& sp) {
    if (!sp.sphere_uv) return sp.uv;
    // The sphere's longitude and colatitude of the unit normal, each mapped to [0, 1].
    return Vec2(0.5f + std::atan2(sp.ng.z, sp.ng.x) * (0.5f * kInvPi),
                std::acos(std::clamp(sp.ng.y, -1.f, 1.f)) * kInvPi);
}

inline const Material& RenderScene::shading_material(const SurfacePoint& sp,
                                                     Material& scratch) const {
    // An untextured material is used as stored, without a copy.
    if (!material_textured[sp.material]) return materials[sp.material];
    Material& m = scratch = materials[sp.material];
    std::visit(
        [&](auto& mat) {
            if constexpr (requires { mat.texture; }) {
                if (mat.texture >= 0)
                    mat.albedo *= textures[size_t(mat.texture)]->lookup(texture_uv(sp));
            }
        },
        m);
    return m;
}

namespace scene_detail {

/// A point of a planar light (a triangle or quad), uniform by area, with its solid-angle density
/// from ref (0 if ref lies in its plane or on it).
template <typename Planar>
inline void sample_planar_light(const Planar& prim, const Light& l, const Vec3& ref, Vec2 u,
                                LightSample& ls) {
    ls.p = prim.sample_area(u, &ls.err);
    ls.n = l.normal;
    Vec3 d = ls.p - ref;
    float dist2 = glm::dot(d, d);
    ls.dist = std::sqrt(dist2);
    ls.pdf = 0.f;
    if (ls.dist > 0.f) {
        ls.wi = d / ls.dist;
        float cosl = std::abs(glm::dot(ls.n, ls.wi));
        ls.pdf = cosl > 0.f ? dist2 / (cosl * l.area) : 0.f;
    }
}

}  // namespace scene_detail

inline bool RenderScene::sample_light(const Vec3& ref, float u_pick, Vec2 u, LightSample& ls,
                                      Color& le) const {
    if (lights.empty()) return false;
    size_t idx = size_t(std::upper_bound(light_cdf.begin() + 1, light_cdf.end(), u_pick) -
                        (light_cdf.begin() + 1));
    idx = std::min(idx, lights.size() - 1);
    while (idx > 0 && light_cdf[idx + 1] == light_cdf[idx])
        --idx;  // never pick a zero-probability slot
    const Light& l = lights[idx];
    float pick = light_cdf[idx + 1] - light_cdf[idx];
    const PrimRef r = l.prim;
    switch (r.kind()) {
        case PrimKind::Sphere:
            ls = spheres[r.index()].sample(ref, u);
            break;
        case PrimKind::Triangle:
            scene_detail::sample_planar_light(triangle(r.index()), l, ref, u, ls);
            break;
        case PrimKind::Quad:
            scene_detail::sample_planar_light(quads[r.index()], l, ref, u, ls);
            break;
    }
    if (!(ls.pdf > 0.f) || !std::isfinite(ls.pdf)) return false;
    ls.pdf *= pick;
    bool front = glm::dot(ls.n, ls.wi) < 0.f;
    le = (front || l.two_sided) ? l.emission : Color(0.f);
    return true;
}

inline float RenderScene::light_pdf(int32_t light, const Vec3& ref, const Vec3& p,
                                    const Vec3& n) const {
    const Light& l = lights[size_t(light)];
    float pick = light_pick_probability(light);
    switch (l.prim.kind()) {
        case PrimKind::Sphere:
            return pick * spheres[l.prim.index()].pdf(ref, p, n);
        case PrimKind::Triangle:
        case PrimKind::Quad:
            break;  // planar: uniform by area
    }
    Vec3 d = p - ref;
    float dist2 = glm::dot(d, d);
    float cosl = std::abs(glm::dot(n, d)) / std::sqrt(dist2);
    return cosl > 0.f ? pick * dist2 / (cosl * l.area) : 0.f;
}

}  // namespace ntraycer
