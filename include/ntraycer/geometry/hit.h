#pragma once
/// The minimal hit record of a ray query, and the surface point derived from it once.
#include <cstdint>

#include "ntraycer/core/math.h"

namespace ntraycer {

/// Primitive kinds; a PrimRef packs the kind in its top 2 bits and the index in the rest.
enum class PrimKind : uint32_t { Triangle = 0, Quad = 1, Sphere = 2 };

/// Packed reference to one primitive of a RenderScene.
struct PrimRef {
    uint32_t bits = 0xFFFFFFFFu;                             ///< kind << 30 | index
    static constexpr uint32_t kIndexMask = (1u << 30) - 1u;  ///< largest index per kind
    /// Reference to primitive `index` of kind `k`.
    static PrimRef make(PrimKind k, uint32_t index) { return {uint32_t(k) << 30 | index}; }
    /// Kind of the referenced primitive.
    PrimKind kind() const { return PrimKind(bits >> 30); }
    /// Index within its kind's array.
    uint32_t index() const { return bits & kIndexMask; }
    /// True for a valid reference.
    bool valid() const { return bits != 0xFFFFFFFFu; }
};

/// Closest-hit record: parameter, primitive-specific coordinates, and the primitive.
struct Hit {
    float t = kInfinity;     ///< ray parameter
    float u = 0.f, v = 0.f;  ///< barycentrics (triangle), (s,t) (quad), unused (sphere)
    PrimRef prim;            ///< what was hit
};

/// Full description of a hit surface point, computed once after the closest hit.
struct SurfacePoint {
    Vec3 p;         ///< position
    Vec3 err{0.f};  ///< per-axis absolute error bound of p
    Vec3 ng;        ///< unit geometric normal (the primitive's front side)
    Vec3 ns;        ///< unit shading normal, same hemisphere as ng
    /// The hit's (u, v): a quad's parameters, a triangle's barycentrics (not set on a sphere:
    /// see sphere_uv). Texture coordinates come from RenderScene::attributes.
    Vec2 uv{0.f};
    /// A sphere's point: its texture coordinates are not stored but computed from ng by
    /// RenderScene::texture_uv when a texture is looked up (they take an atan2 and an acos, and
    /// no untextured material reads them).
    bool sphere_uv = false;
    /// The per-vertex attributes the hit triangle has (TriangleShading flags); they are
    /// interpolated on demand (RenderScene::attributes), so an untextured hit pays nothing.
    uint8_t attrs = 0;
    int32_t shading = -1;   ///< the hit triangle's index into RenderScene::tri_shading, or -1
    float footprint = 0.f;  ///< width of the ray's footprint on the surface, world units (0: none)
    uint32_t material = 0;  ///< index into the material table
    int32_t light = -1;     ///< index into the light list, -1 if not emissive
};

/// A point sampled on a light, seen from a reference point.
struct LightSample {
    Vec3 p;            ///< point on the light
    Vec3 err{0.f};     ///< per-axis absolute error bound of p
    Vec3 n;            ///< unit geometric normal there
    Vec3 wi;           ///< unit direction from the reference point to p
    float dist = 0.f;  ///< distance from the reference point to p
    float pdf = 0.f;   ///< solid-angle density at the reference point (0 = failed sample)
};

}  // namespace ntraycer
