#pragma once
/// RenderScene: the flat, world-space, render-ready scene: typed primitive arrays, material table,
/// light list with its power distribution, and the BVH. Immutable once built.
#include <memory>
#include <type_traits>
#include <vector>

#include "ntraycer/accel/bvh.h"
#include "ntraycer/core/error.h"
#include "ntraycer/core/inline.h"
#include "ntraycer/core/uninit_vector.h"
#include "ntraycer/geometry/quad.h"
#include "ntraycer/geometry/sphere.h"
#include "ntraycer/geometry/triangle.h"
#include "ntraycer/geometry/triangle4.h"
#include "ntraycer/scene/scene_desc.h"

namespace ntraycer {

/// One emissive primitive.
struct Light {
    PrimRef prim;    ///< the primitive
    Color emission;  ///< emitted radiance
    bool two_sided;  ///< emits from both sides
    float area;      ///< surface area
    Vec3 normal{
        0.f};  ///< unit normal of a triangle or quad (its normal(), not recomputed per sample)
    /// The emission varies over the triangle (an emissive texture): `emission` is its mean over
    /// the triangle, which weighs the light's selection, and each sample evaluates the texture.
    bool textured = false;
};

/// The shading attributes of mesh vertices (world space), one entry per vertex in each array
/// some mesh of the scene has (an array no mesh has is empty; a vertex of a mesh without that
/// attribute holds a default there).
struct ShadingVertices {
    std::vector<Vec3>
        normal;  ///< unit normal, or 0 where the file's was unusable (the face normal shades)
    std::vector<Vec4> tangent;  ///< unit tangent (xyz) and bitangent sign (w)
    std::vector<Vec2> uv0;      ///< texture coordinates
    std::vector<Vec2> uv1;      ///< second texture coordinates
    std::vector<Vec4> color;    ///< linear RGBA vertex colour
};

/// A mesh triangle's three vertices in ShadingVertices and which of their attributes it reads.
struct TriangleShading {
    static constexpr uint8_t kNormals = 1, kTangents = 2, kUv0 = 4, kUv1 = 8, kColors = 16;
    /// Vertex k's normal is unusable (stored as 0): kBadNormal0 << k; the face normal stands in.
    static constexpr uint8_t kBadNormal0 = 32, kBadNormals = 32 | 64 | 128;
    uint32_t v[3] = {0, 0, 0};  ///< vertex indices
    uint8_t flags = 0;          ///< attributes present and unusable normals (k*)
    /// sqrt(texture-space area / world area) of the triangle's uv0: the texels per unit length
    /// of a 1 x 1 texture, for the texture level of detail.
    float uv_density = 0.f;
};

/// Room for a material built at a hit (RenderScene::shading_material), left unconstructed until
/// a textured hit needs it, so that untextured hits pay nothing for it (a std::optional would
/// zero its 100-odd bytes for every path).
union MaterialScratch {
    MaterialScratch() {}
    Material m;
};
static_assert(std::is_trivially_destructible_v<Material>);

/// The vertex attributes at a surface point, interpolated over its triangle.
struct SurfaceAttributes {
    Vec2 uv0{0.f};           ///< texture coordinates (the surface's own (u, v) without any)
    Vec2 uv1{0.f};           ///< second texture coordinates
    Vec4 color{1.f};         ///< vertex colour (RGBA), 1 without one
    Vec4 tangent{0.f};       ///< unit tangent (xyz) and bitangent sign (w); 0 without one
    float uv_density = 0.f;  ///< TriangleShading::uv_density (0: unknown)
};

/// Flattened scene.
class RenderScene {
public:
    /// All triangles (inline triangles and mesh faces) in BVH leaf order, four to a block: the
    /// triangle of slot i is lane i % 4 of block i / 4 (triangle(i)). Each leaf's run of
    /// triangles starts at the next free lane unless that would cost it an extra group test,
    /// else at the next block; lanes no triangle takes are padding (prims never names them).
    UninitVector<TriangleBlock> tri_blocks;    ///< (every lane is written by build())
    size_t triangle_count = 0;                 ///< number of triangles (the slots prims names)
    std::vector<TriangleShading> tri_shading;  ///< shading data, indexed by Triangle::shading
    ShadingVertices vertices;                  ///< what tri_shading's vertex indices name
    std::vector<std::shared_ptr<const Texture>> textures;  ///< textures of the materials
    std::vector<PbrTextures> pbr_textures;  ///< texture bindings of Pbr materials (Pbr::textures)
    std::vector<Quad> quads;                ///< all quads
    std::vector<QuadCorners> quad_corners;  ///< quads[i]'s corners for the four-lane test
    std::vector<Sphere> spheres;            ///< all spheres
    std::vector<Material> materials;        ///< material table
    /// What a material does beyond reflecting, one byte per material (k*), read by the path
    /// tracer at every hit instead of asking the material.
    std::vector<uint8_t> material_flags;
    static constexpr uint8_t kTextured = 1;     ///< some texture modifies it at a hit
    static constexpr uint8_t kAbsorbs = 2;      ///< absorption() is not black
    static constexpr uint8_t kBendsNormal = 4;  ///< bends_shading_normal()
    static constexpr uint8_t kCameraOnly = 8;   ///< its emission is seen by camera rays only
    static constexpr uint8_t kTransmits = 16;   ///< transmits()
    /// It emits (not camera-only): a hit on a surface of it that is not a light (its texture's
    /// mean over the triangle came out black) adds the emission unweighted.
    static constexpr uint8_t kEmits = 32;
    /// Its alpha decides at every hit whether a ray passes (pbr alpha mode mask or blend).
    static constexpr uint8_t kAlphaTested = 64;
    /// Camera rays pass its back faces (Pbr::cull_back).
    static constexpr uint8_t kCullBack = 128;
    bool footprints = false;  ///< some texture has mipmaps: rays track their footprint
    /// Some material lets rays other than camera rays through some of its hits (kAlphaTested;
    /// kCameraOnly: an unlit surface is seen by camera rays only, as Blender's importer makes
    /// it): the path tracer then finds their hits with intersect_visible and occluded_visible.
    bool see_through = false;
    /// The same for camera rays (kAlphaTested, or kCullBack).
    bool see_through_camera = false;
    /// Only the seed's four materials, none textured, and no vertex colours: the path tracer's
    /// Plain kernel renders the scene (render/path_tracer.h, Shading).
    bool plain_shading = false;
    std::vector<Light> lights;     ///< emitters with non-zero power
    std::vector<float> light_cdf;  ///< cumulative selection probability, lights.size()+1 entries
    std::vector<PrimRef> prims;    ///< primitives in BVH leaf order
    Bvh bvh;                       ///< hierarchy over prims
    Aabb bounds;                   ///< world bounds
    BackgroundDesc background;     ///< background
    double bvh_build_seconds = 0;  ///< wall time of the BVH build inside build()
    std::vector<std::string> warnings;  ///< degenerate input that was skipped or repaired, counted

    /// Builds from a description: bakes transforms, collects lights, builds the BVH.
    static RenderScene build(const SceneDesc& desc);

    /// A leaf of the BVH that holds only triangles names its first triangle slot, marked by
    /// this bit, instead of its first entry of prims: its test reads the blocks directly, with
    /// no load of prims before the block's address is known. Other leaves name prims[b, e).
    static constexpr uint32_t kTriangleLeaf = 0x80000000u;

    /// The leaf callback of intersect (for Bvh::traverse): the closest hit in leaf [b, e) goes to
    /// hit. Public for the test that compares the instruction sets' traversals.
    auto closest_leaf(const ShearedRay& sr, Hit& hit) const {
        return [this, &sr, &hit](auto isa, uint32_t b, uint32_t e, Ray& r) NT_ALWAYS_INLINE {
            if (b & kTriangleLeaf) {
                const uint32_t s0 = b & ~kTriangleLeaf;
                return intersect_triangle_slots(
                    isa, tri_blocks.data(), s0, s0 + (e - b), sr, r,
                    [&](const Hit4& h4, uint32_t base) NT_ALWAYS_INLINE {
                        r.tmax = hit.t = h4.t;
                        hit.u = h4.b1;
                        hit.v = h4.b2;
                        hit.prim = PrimRef::make(PrimKind::Triangle, base + uint32_t(h4.lane));
                    });
            }
            bool any = false;
            for (uint32_t i = b; i < e;) {
                if (prims[i].kind() == PrimKind::Triangle) {
                    // Up to four triangles of one block, tested together (same results as one
                    // by one); the hit's lane is its block lane.
                    const uint32_t slot = prims[i].index(), first = i - (slot & 3u);
                    const Hit4 h4 =
                        intersect_triangle_block(tri_blocks[slot >> 2], triangle_run(i, e), sr, r);
                    if (h4.lane >= 0) {
                        r.tmax = hit.t = h4.t;
                        hit.u = h4.b1;
                        hit.v = h4.b2;
                        hit.prim = prims[first + uint32_t(h4.lane)];
                        any = true;
                    }
                    continue;
                }
                if (intersect_prim(prims[i], sr, r, hit)) {
                    hit.prim = prims[i];
                    r.tmax = hit.t;
                    any = true;
                }
                ++i;
            }
            return any;
        };
    }
    /// occluded's leaf callback: whether anything in leaf [b, e) blocks the ray.
    auto occluded_leaf(const ShearedRay& sr) const {
        return [this, &sr](auto isa, uint32_t b, uint32_t e, Ray& rr) NT_ALWAYS_INLINE {
            if (b & kTriangleLeaf) {
                const uint32_t s0 = b & ~kTriangleLeaf;
                return intersect_triangle_slots<true>(
                    isa, tri_blocks.data(), s0, s0 + (e - b), sr, rr,
                    [](const Hit4&, uint32_t) NT_ALWAYS_INLINE {});
            }
            Hit h;
            for (uint32_t i = b; i < e;) {
                if (prims[i].kind() == PrimKind::Triangle) {
                    const TriangleBlock& block = tri_blocks[prims[i].index() >> 2];
                    if (intersect_triangle_block<true>(block, triangle_run(i, e), sr, rr).lane >= 0)
                        return true;
                    continue;
                }
                if (intersect_prim(prims[i], sr, rr, h)) return true;
                ++i;
            }
            return false;
        };
    }
    /// Closest hit along ray in (tmin, tmax]; shrinks ray.tmax.
    bool intersect(Ray& ray, Hit& hit) const {
        const ShearedRay sr = sheared(ray);  // o and d stay fixed during traversal
        return bvh.traverse<false>(ray, closest_leaf(sr, hit));
    }
    /// At most this many surfaces a ray passes through (alpha, unlit) before the next one
    /// counts as hit whatever its alpha, so that a ray's cost stays bounded.
    static constexpr int kMaxSeeThrough = 64;
    /// The closest hit that stops the ray: hits that the material lets through
    /// (passes_through) are skipped and the search goes on beyond them. `camera`: the ray is a
    /// camera ray (unlit surfaces stop camera rays only). Out of line, with occluded_visible:
    /// inlined into the flattened tile kernel, their code slowed scenes that never use them.
    [[gnu::noinline]] bool intersect_visible(Ray& ray, Hit& hit, bool camera) const {
        const float tmax = ray.tmax;
        for (int layer = 0;; ++layer) {
            if (!intersect(ray, hit)) return false;
            if (layer == kMaxSeeThrough || !passes_through(hit, ray, camera)) return true;
            // Beyond this hit: t > hit.t (every primitive test is strict at tmin).
            ray.tmin = hit.t;
            ray.tmax = tmax;
            hit = Hit{};
        }
    }
    /// occluded() for a scene with see-through surfaces: blocked by a surface that stops the ray.
    [[gnu::noinline]] bool occluded_visible(Ray ray) const {
        Hit hit;
        return intersect_visible(ray, hit, false);
    }
    /// Whether the ray passes through its hit: an unlit surface for a ray that is not a camera
    /// ray, the back face of a culling material (Pbr::cull_back) for a camera ray, a mask
    /// below its alpha cutoff, a blend surface with probability 1 - alpha (decided by a hash of
    /// the ray and the primitive, so each ray draws anew).
    bool passes_through(const Hit& hit, const Ray& ray, bool camera) const;
    /// The material index of a primitive.
    uint32_t material_of(PrimRef p) const {
        switch (p.kind()) {
            case PrimKind::Triangle:
                return triangle(p.index()).material;
            case PrimKind::Quad:
                return quads[p.index()].material;
            case PrimKind::Sphere:
                return spheres[p.index()].material;
        }
        NT_UNREACHABLE();
    }
    /// The ray's shear for the triangle and quad tests, or an invalid one (never read) in a
    /// scene of spheres only.
    NT_ALWAYS_INLINE ShearedRay sheared(const Ray& ray) const {
        return triangle_count + quads.size() > 0 ? ShearedRay(ray) : ShearedRay();
    }
    /// True if anything blocks ray in (tmin, tmax]. The ray is taken by value and traversed as
    /// it is: a local copy (`Ray r = ray`) is built by GCC from two 8-byte stores and read back
    /// with one 16-byte load, which the stores cannot forward to.
    bool occluded(Ray ray) const {
        const ShearedRay sr = sheared(ray);
        return bvh.traverse<true>(ray, occluded_leaf(sr));
    }
    /// The triangles of leaf slots i, i+1, ... that share a block (stopping at e, at another
    /// kind, at the block's end or where the next triangle does not take the next lane; prims[i]
    /// must be a triangle): advances i past them and returns their mask of block lanes. build()
    /// places a leaf's triangles in its slot order, so a run is usually a whole group of four.
    NT_ALWAYS_INLINE int triangle_run(uint32_t& i, uint32_t e) const {
        const uint32_t t0 = prims[i].index(), lane0 = t0 & 3u;
        uint32_t n = 0;
        do {
            ++n;
            ++i;
        } while (lane0 + n < 4 && i < e &&
                 prims[i].bits == PrimRef::make(PrimKind::Triangle, t0 + n).bits);
        return block_lanes(t0, t0 + n);
    }
    /// Calls fn(PrimRef) for each primitive of the BVH leaf [b, e) (as traversal gives it), in
    /// order.
    template <typename Fn>
    void for_each_leaf_prim(uint32_t b, uint32_t e, Fn&& fn) const {
        if (b & kTriangleLeaf) {
            for (uint32_t s = b & ~kTriangleLeaf, k = 0; k < e - b; ++k)
                fn(PrimRef::make(PrimKind::Triangle, s + k));
        } else {
            for (uint32_t i = b; i < e; ++i) fn(prims[i]);
        }
    }
    /// The triangle of slot i.
    Triangle triangle(uint32_t i) const { return tri_blocks[i >> 2].triangle(int(i & 3u)); }
    /// Primitive test by reference: a switch on the kind (a kernel specialised on the kinds a
    /// scene has is no faster; docs/performance-log.md).
    NT_ALWAYS_INLINE bool intersect_prim(PrimRef p, const ShearedRay& sr, const Ray& r,
                                         Hit& h) const {
        switch (p.kind()) {
            case PrimKind::Triangle:
                return triangle(p.index()).intersect(sr, r, h);
            case PrimKind::Quad:
                return intersect_quad(quad_corners[p.index()], sr, r, h);
            case PrimKind::Sphere:
                return spheres[p.index()].intersect(r, h);
        }
        NT_UNREACHABLE();
    }
    /// Full surface point of a hit of ray.
    SurfacePoint surface(const Hit& hit, const Ray& ray) const;
    /// The material flags of a surface point's material.
    uint8_t flags(const SurfacePoint& sp) const { return material_flags[sp.material]; }
    /// Whether a texture or a vertex colour changes the material at `sp` (else shading_material
    /// returns the stored one).
    bool varies(const SurfacePoint& sp) const {
        return (material_flags[sp.material] & kTextured) || (sp.attrs & TriangleShading::kColors);
    }
    /// The material at a surface point with its textures and vertex colour applied; `sp`'s
    /// shading normal may change (a normal map). Returns the stored material where nothing
    /// changes it, else the material built in `scratch`.
    const Material& shading_material(SurfacePoint& sp, MaterialScratch& scratch) const;
    /// The same, as a copy.
    Material shading_material(SurfacePoint sp) const {
        MaterialScratch scratch;
        return shading_material(sp, scratch);
    }
    /// A surface point's interpolated vertex attributes (defaults where the mesh has none).
    SurfaceAttributes attributes(const SurfacePoint& sp) const;
    /// A texture binding's coordinates (its texCoord set, after its transform).
    static Vec2 binding_uv(const TextureBinding& b, const SurfaceAttributes& a);
    /// A texture binding's value at a surface point, filtered by its footprint (`filtered`) or
    /// at full resolution.
    Vec4 texture_value(const TextureBinding& b, const SurfacePoint& sp, const SurfaceAttributes& a,
                       bool filtered = true) const;
    /// A grey alpha map's value (PbrTextures::alpha): its alpha channel, or its red one.
    float alpha_map_value(const TextureBinding& b, const SurfacePoint& sp,
                          const SurfaceAttributes& a, bool filtered = true) const;
    /// The radiance a textured light (Light::textured) emits at its triangle's (u, v), from
    /// the side it emits on.
    Color light_emission_at(const Light& l, Vec2 uv) const;
    /// The mean radiance a triangle's material emits over the triangle: its emissive texture
    /// averaged at 16 stratified points from the mip level whose texels are that large.
    Color mean_emission(const Triangle& t) const;
    /// Applies a Pbr material's textures at a surface point (its normal map to sp.ns).
    void apply_pbr_textures(Pbr& p, SurfacePoint& sp, const SurfaceAttributes& a) const;
    /// A surface point's own texture coordinates: a quad's or triangle's (u, v), a sphere's
    /// computed from its normal (a mesh's uv0 comes from attributes).
    static Vec2 texture_uv(const SurfacePoint& sp);

    /// Background radiance in direction d.
    Color background_radiance(const Vec3& d) const {
        if (!background.gradient) return background.color;
        float t = std::clamp(glm::normalize(d).y, 0.f, 1.f);
        return (1.f - t) * background.horizon + t * background.zenith;
    }

    /// Picks a light (proportional to power) and samples a point on it as seen from ref.
    /// Returns the emitted radiance toward ref (0 if the sample sees its back side);
    /// ls.pdf includes the selection probability. False if the scene has no lights.
    bool sample_light(const Vec3& ref, float u_pick, Vec2 u, LightSample& ls, Color& le) const;
    /// Density (selection probability x solid angle pdf) of sample_light producing point p with
    /// normal n on light `light` from ref.
    float light_pdf(int32_t light, const Vec3& ref, const Vec3& p, const Vec3& n) const;
    /// Selection probability of one light.
    float light_pick_probability(int32_t light) const {
        return light_cdf[size_t(light) + 1] - light_cdf[size_t(light)];
    }

    /// Total number of primitives.
    size_t primitive_count() const { return triangle_count + quads.size() + spheres.size(); }
    /// Bytes used by geometry and BVH.
    size_t memory_bytes() const;
    /// Upper estimate of the bytes build() will allocate for a description (primitives after
    /// instancing, shading data, BVH and its build temporaries), computed from counts alone so
    /// that a file whose counts are huge is refused before anything is allocated.
    static double estimate_build_bytes(const SceneDesc& desc, size_t* primitives = nullptr);
    /// The part of estimate_build_bytes per triangle (without shading vertices), for loaders
    /// that refuse a file from its counts before they build its description.
    static double bytes_per_triangle();
};

}  // namespace ntraycer

#include "ntraycer/scene/render_scene_queries.h"
