#pragma once
/// Definitions of RenderScene's per-ray queries (surface points, materials, light sampling),
/// inline so that a kernel compiled for another instruction set (renderer.cpp's AVX2 tile
/// kernel) inlines them instead of calling the baseline copies. Included by render_scene.h only.
#include <algorithm>
#include <bit>
#include <cmath>
#include <memory>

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
                sp.shading = t.shading;
                sp.attrs = sh.flags;
                if (sh.flags & TriangleShading::kNormals) {
                    const ShadingVertices& sv = vertices;
                    const float b0 = 1.f - hit.u - hit.v;
                    Vec3 n = b0 * sv.normal[sh.v[0]] + hit.u * sv.normal[sh.v[1]] +
                             hit.v * sv.normal[sh.v[2]];
                    // A vertex whose normal was unusable (stored as 0) takes the face normal.
                    if (sh.flags & TriangleShading::kBadNormals) [[unlikely]] {
                        const uint8_t bad = sh.flags;
                        const float w =
                            ((bad & TriangleShading::kBadNormal0) ? b0 : 0.f) +
                            ((bad & (TriangleShading::kBadNormal0 << 1)) ? hit.u : 0.f) +
                            ((bad & (TriangleShading::kBadNormal0 << 2)) ? hit.v : 0.f);
                        n += w * sp.ng;
                    }
                    float len = glm::length(n);
                    // The shading normal is put on the geometric normal's side: the geometric
                    // normal alone decides front and back.
                    if (len > 0.f && std::isfinite(len))
                        sp.ns = (glm::dot(n, sp.ng) < 0.f ? -n : n) / len;
                }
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

inline SurfaceAttributes RenderScene::attributes(const SurfacePoint& sp) const {
    SurfaceAttributes a;
    a.uv0 = texture_uv(sp);
    if (sp.shading < 0) return a;
    const TriangleShading& sh = tri_shading[size_t(sp.shading)];
    const ShadingVertices& sv = vertices;
    const float b1 = sp.uv.x, b2 = sp.uv.y, b0 = 1.f - b1 - b2;
    auto lerp = [&](const auto& attr) {
        return b0 * attr[sh.v[0]] + b1 * attr[sh.v[1]] + b2 * attr[sh.v[2]];
    };
    if (sh.flags & TriangleShading::kUv0) {
        a.uv0 = lerp(sv.uv0);
        a.uv_density = sh.uv_density;
    }
    if (sh.flags & TriangleShading::kUv1) a.uv1 = lerp(sv.uv1);
    if (sh.flags & TriangleShading::kColors) a.color = lerp(sv.color);
    if (sh.flags & TriangleShading::kTangents)
        a.tangent = Vec4(Vec3(lerp(sv.tangent)), sv.tangent[sh.v[0]].w < 0.f ? -1.f : 1.f);
    return a;
}

inline Vec2 RenderScene::binding_uv(const TextureBinding& b, const SurfaceAttributes& a) {
    const Vec2 uv = b.texcoord == 1 ? a.uv1 : a.uv0;
    if (!b.transformed) return uv;
    return Vec2(b.m[0] * uv.x + b.m[1] * uv.y + b.m[2], b.m[3] * uv.x + b.m[4] * uv.y + b.m[5]);
}

inline Vec4 RenderScene::texture_value(const TextureBinding& b, const SurfacePoint& sp,
                                       const SurfaceAttributes& a, bool filtered) const {
    const Vec2 uv = binding_uv(b, a);
    const Texture& t = *textures[size_t(b.texture)];
    // Level of detail: log2 of the footprint in texels (its world width x texels per unit).
    float lod = 0.f;
    if (filtered && sp.footprint > 0.f && a.uv_density > 0.f)
        lod = std::log2(sp.footprint * a.uv_density * std::sqrt(float(t.width) * float(t.height)));
    return t.lookup(uv, lod);
}

inline const Material& RenderScene::shading_material(SurfacePoint& sp,
                                                     MaterialScratch& scratch) const {
    // An untextured material on a surface without vertex colours is used as stored, unchanged.
    if (!varies(sp)) return materials[sp.material];
    Material& m = *std::construct_at(&scratch.m, materials[sp.material]);
    const SurfaceAttributes a = attributes(sp);
    std::visit(
        [&](auto& mat) {
            if constexpr (requires { mat.texture; }) {
                if (mat.texture >= 0)
                    mat.albedo *= Color(textures[size_t(mat.texture)]->lookup(a.uv0));
                mat.albedo *= Color(a.color);
            }
            if constexpr (requires { mat.textures; }) {
                mat.base_color *= Color(a.color);
                mat.alpha *= a.color.w;
                if (mat.textures >= 0) apply_pbr_textures(mat, sp, a);
            }
        },
        m);
    return m;
}

inline void RenderScene::apply_pbr_textures(Pbr& p, SurfacePoint& sp,
                                            const SurfaceAttributes& a) const {
    const PbrTextures& tx = pbr_textures[size_t(p.textures)];
    if (tx.base_color.bound()) {
        const Vec4 v = texture_value(tx.base_color, sp, a);
        p.base_color *= Color(v);
        p.alpha *= v.w;
    }
    if (tx.roughness.bound()) p.roughness *= texture_value(tx.roughness, sp, a).x;
    if (tx.metallic.bound()) p.metallic *= texture_value(tx.metallic, sp, a).x;
    if (tx.alpha.bound()) p.alpha *= alpha_map_value(tx.alpha, sp, a);
    if (tx.metallic_roughness.bound()) {
        const Vec4 v = texture_value(tx.metallic_roughness, sp, a);
        p.roughness *= v.y;
        p.metallic *= v.z;
    }
    // Emission at full resolution: light sampling evaluates it so (light_emission_at), and
    // both strategies must see the same emitted radiance for MIS to stay unbiased.
    if (tx.emissive.bound()) p.emissive *= Color(texture_value(tx.emissive, sp, a, false));
    if (tx.transmission.bound()) p.transmission *= texture_value(tx.transmission, sp, a).x;
    if (tx.clearcoat.bound()) p.clearcoat *= texture_value(tx.clearcoat, sp, a).x;
    if (tx.clearcoat_roughness.bound())
        p.clearcoat_roughness *= texture_value(tx.clearcoat_roughness, sp, a).y;
    if (tx.specular.bound()) p.specular *= texture_value(tx.specular, sp, a).w;
    if (tx.specular_color.bound())
        p.specular_color *= Color(texture_value(tx.specular_color, sp, a));
    if (tx.normal.bound() && a.tangent != Vec4(0.f)) {
        // Tangent space: T along +u, B = cross(N, T) w up the image, N the shading normal.
        const Vec3 n = sp.ns;
        Vec3 t = Vec3(a.tangent) - n * glm::dot(n, Vec3(a.tangent));
        const float tl = glm::length(t);
        if (tl > 0.f && std::isfinite(tl)) {
            t /= tl;
            const Vec3 b = glm::cross(n, t) * a.tangent.w;
            const Vec4 v = texture_value(tx.normal, sp, a);
            const Vec3 c(tx.normal.scale * (2.f * v.x - 1.f), tx.normal.scale * (2.f * v.y - 1.f),
                         2.f * v.z - 1.f);
            const Vec3 mapped = c.x * t + c.y * b + c.z * n;
            const float ml = glm::length(mapped);
            if (ml > 0.f && std::isfinite(ml)) sp.ns = mapped / ml;
        }
    }
}

inline float RenderScene::alpha_map_value(const TextureBinding& b, const SurfacePoint& sp,
                                          const SurfaceAttributes& a, bool filtered) const {
    const Vec4 v = texture_value(b, sp, a, filtered);
    return textures[size_t(b.texture)]->has_alpha ? v.w : v.x;
}

inline bool RenderScene::passes_through(const Hit& hit, const Ray& ray, bool camera) const {
    const uint32_t m = material_of(hit.prim);
    const uint8_t f = material_flags[m];
    if (!(f & (kAlphaTested | kCameraOnly | kCullBack))) return false;
    if ((f & kCameraOnly) && !camera) return true;
    if ((f & kCullBack) && camera && glm::dot(surface(hit, ray).ng, ray.d) > 0.f) return true;
    if (!(f & kAlphaTested)) return false;
    // Alpha at the hit: the factor x the base colour texture's alpha x the vertex alpha, read
    // at full resolution (a ray's footprint is not known here).
    const Pbr& p = std::get<Pbr>(materials[m]);
    const SurfacePoint sp = surface(hit, ray);
    float alpha = p.alpha;
    if (p.textures >= 0 || (sp.attrs & TriangleShading::kColors)) {
        const SurfaceAttributes a = attributes(sp);
        alpha *= a.color.w;
        if (p.textures >= 0) {
            const PbrTextures& tx = pbr_textures[size_t(p.textures)];
            if (tx.base_color.bound()) alpha *= texture_value(tx.base_color, sp, a, false).w;
            if (tx.alpha.bound()) alpha *= alpha_map_value(tx.alpha, sp, a, false);
        }
    }
    if (p.alpha_mode == AlphaMode::Mask) return alpha < p.alpha_cutoff;
    // Blend: a uniform number from the ray and the primitive (splitmix64 finaliser).
    auto bits = [](float x) { return uint64_t(std::bit_cast<uint32_t>(x)); };
    uint64_t z = (bits(ray.o.x) << 32 | bits(ray.o.y)) ^
                 (bits(ray.o.z) << 32 | bits(ray.d.x)) * 0x9E3779B97F4A7C15ull ^
                 (bits(ray.d.y) << 32 | bits(ray.d.z)) * 0xC2B2AE3D27D4EB4Full ^
                 uint64_t(hit.prim.bits) * 0x165667B19E3779F9ull;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return float(z >> 40) * 0x1p-24f >= alpha;
}

inline Color RenderScene::light_emission_at(const Light& l, Vec2 uv) const {
    const Triangle t = triangle(l.prim.index());
    SurfacePoint sp;
    sp.uv = uv;
    sp.material = t.material;
    sp.shading = t.shading;
    if (t.shading >= 0) sp.attrs = tri_shading[size_t(t.shading)].flags;
    const Pbr& p = std::get<Pbr>(materials[t.material]);
    const TextureBinding& b = pbr_textures[size_t(p.textures)].emissive;
    return p.emissive * Color(texture_value(b, sp, attributes(sp), false));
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
    if (!(front || l.two_sided)) {
        le = Color(0.f);
    } else if (l.textured) [[unlikely]] {
        // The point's (u, v) on the triangle: sample_area's mapping of u.
        le = light_emission_at(l, sample_uniform_triangle(u));
    } else {
        le = l.emission;
    }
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
