#include "ntraycer/scene/render_scene.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>

#include "ntraycer/core/error.h"
#include "ntraycer/core/overloaded.h"

namespace ntraycer {

namespace {

Vec3 xform_point(const Mat4& m, const Vec3& p) { return Vec3(m * glm::vec4(p, 1.f)); }
Vec3 xform_vector(const Mat4& m, const Vec3& v) { return Vec3(m * glm::vec4(v, 0.f)); }

/// Stable compaction in parallel: `keep(i)` is asked once for each i in [0, n) (in blocks, in
/// parallel), `sized(kept)` is told how many were kept, then `put(i, slot, kept_i)` sees every i
/// with the slot it takes among the kept ones in order (slot is meaningless when not kept).
/// Returns the number kept.
template <typename Keep, typename Sized, typename Put>
size_t compact_in_order(size_t n, Keep&& keep, Sized&& sized, Put&& put) {
    constexpr size_t kBlock = 1 << 14;
    const size_t nblocks = (n + kBlock - 1) / kBlock;
    std::vector<size_t> start(nblocks + 1, 0);
    std::vector<uint8_t> kept(n);
    tbb::parallel_for(size_t(0), nblocks, [&](size_t b) {
        size_t c = 0;
        for (size_t i = b * kBlock; i < std::min(n, (b + 1) * kBlock); ++i) c += kept[i] = keep(i);
        start[b + 1] = c;
    });
    for (size_t b = 0; b < nblocks; ++b) start[b + 1] += start[b];
    sized(start[nblocks]);
    tbb::parallel_for(size_t(0), nblocks, [&](size_t b) {
        size_t slot = start[b];
        for (size_t i = b * kBlock; i < std::min(n, (b + 1) * kBlock); ++i) {
            put(i, slot, kept[i] != 0);
            slot += kept[i];
        }
    });
    return start[nblocks];
}

/// Bytes of every shading attribute of one vertex, for the memory estimate.
constexpr size_t kShadingVertexBytes =
    sizeof(Vec3) + sizeof(Vec4) + 2 * sizeof(Vec2) + sizeof(Vec4);

/// Which shading attributes a mesh has (TriangleShading::k*).
uint8_t mesh_attributes(const MeshData& m) {
    const size_t nv = m.positions.size();
    auto has = [&](size_t n) { return n == nv && n > 0; };
    return uint8_t((has(m.normals.size()) ? TriangleShading::kNormals : 0) |
                   (has(m.tangents.size()) ? TriangleShading::kTangents : 0) |
                   (has(m.uvs.size()) ? TriangleShading::kUv0 : 0) |
                   (has(m.uvs1.size()) ? TriangleShading::kUv1 : 0) |
                   (has(m.colors.size()) ? TriangleShading::kColors : 0));
}

/// Bakes one mesh instance into world-space triangles (and shading data when present), in
/// parallel: vertices and their attributes are transformed once each into `s.vertices` (whose
/// arrays `used` says the scene has), degenerate faces are found, then the kept faces are
/// written in order.
void add_mesh(RenderScene& s, std::vector<Triangle>& tris, const MeshData& m, const Mat4& x,
              uint32_t material, uint8_t used, size_t& degenerate,
              std::atomic<size_t>& bad_normals) {
    const uint8_t attrs = mesh_attributes(m);
    const bool has_n = attrs & TriangleShading::kNormals;
    const glm::mat3 lin(x), nx = glm::transpose(glm::inverse(lin));
    const float handedness = glm::determinant(lin) < 0.f ? -1.f : 1.f;
    const size_t nf = m.indices.size() / 3, nv = m.positions.size();
    std::vector<Vec3> wp(nv);
    std::vector<uint8_t> n_ok(has_n ? nv : 0);
    ShadingVertices& sv = s.vertices;
    // The mesh's vertices in the scene's attribute arrays, after those of earlier meshes.
    size_t v0 = 0;
    if (attrs) {
        v0 = std::max(
            {sv.normal.size(), sv.tangent.size(), sv.uv0.size(), sv.uv1.size(), sv.color.size()});
        if (used & TriangleShading::kNormals) sv.normal.resize(v0 + nv, Vec3(0.f));
        if (used & TriangleShading::kTangents) sv.tangent.resize(v0 + nv, Vec4(0.f));
        if (used & TriangleShading::kUv0) sv.uv0.resize(v0 + nv, Vec2(0.f));
        if (used & TriangleShading::kUv1) sv.uv1.resize(v0 + nv, Vec2(0.f));
        if (used & TriangleShading::kColors) sv.color.resize(v0 + nv, Vec4(1.f));
    }
    tbb::parallel_for(tbb::blocked_range<size_t>(0, nv, 1 << 13), [&](const auto& r) {
        for (size_t v = r.begin(); v < r.end(); ++v) {
            wp[v] = xform_point(x, m.positions[v]);
            if (has_n) {
                Vec3 n = nx * m.normals[v];
                float len = glm::length(n);
                n_ok[v] = len > 0.f && std::isfinite(len);
                sv.normal[v0 + v] = n_ok[v] ? n / len : Vec3(0.f);
            }
            if (attrs & TriangleShading::kTangents) {
                const Vec3 t = lin * Vec3(m.tangents[v]);
                const float len = glm::length(t);
                sv.tangent[v0 + v] =
                    len > 0.f && std::isfinite(len)
                        ? Vec4(t / len, m.tangents[v].w < 0.f ? -handedness : handedness)
                        : Vec4(0.f);
            }
            if (attrs & TriangleShading::kUv0) sv.uv0[v0 + v] = m.uvs[v];
            if (attrs & TriangleShading::kUv1) sv.uv1[v0 + v] = m.uvs1[v];
            if (attrs & TriangleShading::kColors) sv.color[v0 + v] = m.colors[v];
        }
    });
    auto make = [&](size_t f) {
        return Triangle{wp[m.indices[3 * f]], wp[m.indices[3 * f + 1]], wp[m.indices[3 * f + 2]],
                        material, -1};
    };
    const size_t t0 = tris.size(), s0 = s.tri_shading.size();
    const size_t kept = compact_in_order(
        nf,
        [&](size_t f) {
            return glm::length(make(f).cross_normal()) > 0.f;
        },  // skip degenerate faces
        [&](size_t count) {
            tris.resize(t0 + count);
            if (attrs) s.tri_shading.resize(s0 + count);
        },
        [&](size_t f, size_t slot, bool keep) {
            if (!keep) return;
            Triangle tri = make(f);
            if (attrs) {
                TriangleShading& sh = s.tri_shading[s0 + slot];
                sh.flags = attrs;
                for (int k = 0; k < 3; ++k) {
                    const uint32_t v = m.indices[3 * f + size_t(k)];
                    if (has_n && !n_ok[v]) {
                        bad_normals.fetch_add(1, std::memory_order_relaxed);
                        sh.flags |= uint8_t(TriangleShading::kBadNormal0 << k);
                    }
                    sh.v[k] = uint32_t(v0 + v);
                }
                if (attrs & TriangleShading::kUv0) {
                    const Vec2 a = m.uvs[m.indices[3 * f]], b = m.uvs[m.indices[3 * f + 1]],
                               c = m.uvs[m.indices[3 * f + 2]];
                    const float uv_area =
                        0.5f * std::abs((b.x - a.x) * (c.y - a.y) - (c.x - a.x) * (b.y - a.y));
                    sh.uv_density = std::sqrt(uv_area / tri.area());
                }
                tri.shading = int32_t(s0 + slot);
            }
            tris[t0 + slot] = tri;
        });
    degenerate += nf - kept;
}

/// Gives each triangle its slot in the blocks of four, in leaf order (`leaves`, the BVH's
/// leaves in slot order): `prims` is in leaf order,
/// slot_at[i] receives the slot of the triangle prims[i] (other kinds are left alone). Each
/// leaf's runs of consecutive triangles are placed by triangle_run_start. Returns, per block,
/// the mask of the lanes that hold a triangle (the others are padding).
std::vector<uint8_t> place_triangle_runs(const std::vector<BvhLeafRef>& leaves,
                                         const std::vector<PrimRef>& prims,
                                         UninitVector<uint32_t>& slot_at) {
    std::vector<uint8_t> lanes;
    size_t cur = 0;
    for (const BvhLeafRef& leaf : leaves) {
        uint32_t run = leaf.first;
        for (uint32_t i = leaf.first; i <= leaf.first + leaf.count; ++i) {
            if (i < leaf.first + leaf.count && prims[i].kind() == PrimKind::Triangle) continue;
            if (i > run) {
                cur = triangle_run_start(cur, i - run);
                lanes.resize((cur + (i - run) + 3) / 4, 0);
                for (uint32_t k = run; k < i; ++k, ++cur) {
                    slot_at[k] = uint32_t(cur);
                    lanes[cur / 4] = uint8_t(lanes[cur / 4] | (1u << (cur % 4)));
                }
            }
            run = i + 1;
        }
    }
    return lanes;
}

}  // namespace

RenderScene RenderScene::build(const SceneDesc& desc) {
    RenderScene s;
    s.background = desc.background;
    s.textures = desc.textures;
    s.pbr_textures = desc.pbr_textures;
    for (const auto& m : desc.materials) s.materials.push_back(m.material);
    if (s.materials.empty()) s.materials.push_back(Lambertian{});
    for (const Material& m : s.materials) {
        const bool textured = std::visit(
            [](const auto& x) {
                if constexpr (requires { x.texture; })
                    return x.texture >= 0;
                else if constexpr (requires { x.textures; })
                    return x.textures >= 0;
                else
                    return false;
            },
            m);
        s.material_flags.push_back(uint8_t(
            (textured ? kTextured : 0) | (!is_black(absorption(m)) ? kAbsorbs : 0) |
            (bends_shading_normal(m) ? kBendsNormal : 0) |
            (emission(m).camera_only ? kCameraOnly : 0) | (transmits(m) ? kTransmits : 0) |
            (!emission(m).camera_only && max_component(emission(m).radiance) > 0.f ? kEmits : 0) |
            (std::holds_alternative<Pbr>(m) && std::get<Pbr>(m).alpha_mode != AlphaMode::Opaque
                 ? kAlphaTested
                 : 0) |
            (std::holds_alternative<Pbr>(m) && std::get<Pbr>(m).cull_back ? kCullBack : 0)));
        s.see_through = s.see_through || (s.material_flags.back() & (kAlphaTested | kCameraOnly));
        s.see_through_camera =
            s.see_through_camera || (s.material_flags.back() & (kAlphaTested | kCullBack));
    }
    for (const auto& t : s.textures)
        s.footprints = s.footprints || (t->mipmaps && t->levels.size() > 1);

    // Bake transforms into world-space primitives.
    std::vector<Triangle> tris;  // in the order of the description (tri_blocks after the BVH)
    size_t degenerate = 0;
    std::atomic<size_t> bad_normals{0};
    uint8_t used_attributes = 0;  // the shading attributes some mesh has
    for (const auto& o : desc.objects)
        if (auto* ms = std::get_if<MeshShape>(&o.shape))
            used_attributes |= mesh_attributes(*ms->data);
    s.plain_shading =
        !(used_attributes & TriangleShading::kColors) &&
        std::none_of(s.materials.begin(), s.materials.end(),
                     [](const Material& m) { return std::holds_alternative<Pbr>(m); }) &&
        std::none_of(s.material_flags.begin(), s.material_flags.end(),
                     [](uint8_t f) { return (f & kTextured) != 0; });
    for (const auto& o : desc.objects) {
        const Mat4& x = o.transform;
        std::visit(Overloaded{
                       [&](const SphereShape& sp) {
                           float scale = glm::length(Vec3(x[0]));
                           s.spheres.push_back(
                               {xform_point(x, sp.center), sp.radius * scale, o.material, -1});
                       },
                       [&](const QuadShape& q) {
                           s.quads.push_back({xform_point(x, q.origin), xform_vector(x, q.u),
                                              xform_vector(x, q.v), o.material, -1});
                       },
                       [&](const TriangleShape& t) {
                           tris.push_back({xform_point(x, t.p0), xform_point(x, t.p1),
                                           xform_point(x, t.p2), o.material, -1});
                       },
                       [&](const MeshShape& ms) {
                           add_mesh(s, tris, *ms.data, x, o.material, used_attributes, degenerate,
                                    bad_normals);
                       },
                   },
                   o.shape);
    }
    if (degenerate)
        s.warnings.push_back(std::to_string(degenerate) + " zero-area mesh triangles skipped");
    if (bad_normals.load())
        s.warnings.push_back(
            std::to_string(bad_normals.load()) +
            " zero-length or non-finite vertex normals replaced by the face normal");
    // Block padding takes fewer slots than triangles (place_triangle_runs).
    NT_CHECK(tris.size() <= PrimRef::kIndexMask / 2 && s.quads.size() <= PrimRef::kIndexMask &&
             s.spheres.size() <= PrimRef::kIndexMask);

    s.quad_corners.reserve(s.quads.size());
    for (const Quad& q : s.quads) s.quad_corners.emplace_back(q);

    // Lights, selected proportionally to emitted power (luminance x area x pi x sides).
    std::vector<float> power;
    // A triangle with an emissive texture is weighed by the texture's mean over it.
    auto add_light = [&](PrimRef ref, uint32_t mat, float area, Vec3 normal, int32_t& light_slot,
                         const Triangle* tri) {
        const Emission em = emission(s.materials[mat]);
        if (em.camera_only) return;  // an unlit surface lights nothing
        const bool textured =
            tri && (s.material_flags[mat] & kTextured) &&
            std::holds_alternative<Pbr>(s.materials[mat]) &&
            s.pbr_textures[size_t(std::get<Pbr>(s.materials[mat]).textures)].emissive.bound();
        const Color e = textured ? s.mean_emission(*tri) : em.radiance;
        const bool two = em.two_sided;
        if (!(max_component(e) > 0.f) || !(area > 0.f)) return;
        light_slot = int32_t(s.lights.size());
        s.lights.push_back({ref, e, two, area, normal, textured});
        power.push_back(std::max(luminance(e), 1e-6f * max_component(e)) * area * kPi *
                        (two ? 2.f : 1.f));
    };
    for (uint32_t i = 0; i < tris.size(); ++i)
        add_light(PrimRef::make(PrimKind::Triangle, i), tris[i].material, tris[i].area(),
                  tris[i].normal(), tris[i].light, &tris[i]);
    for (uint32_t i = 0; i < s.quads.size(); ++i)
        add_light(PrimRef::make(PrimKind::Quad, i), s.quads[i].material, s.quads[i].area(),
                  s.quads[i].normal(), s.quads[i].light, nullptr);
    for (uint32_t i = 0; i < s.spheres.size(); ++i)
        add_light(PrimRef::make(PrimKind::Sphere, i), s.spheres[i].material, s.spheres[i].area(),
                  Vec3(0.f), s.spheres[i].light, nullptr);
    double total = 0;
    for (float p : power) total += p;
    s.light_cdf.assign(1, 0.f);
    double acc = 0;
    for (size_t i = 0; i < power.size(); ++i) {
        acc += power[i];
        s.light_cdf.push_back(i + 1 == power.size() ? 1.f : float(acc / total));
    }

    // BVH over all primitives.
    std::vector<PrimRef> refs;
    refs.reserve(tris.size() + s.quads.size() + s.spheres.size());
    for (uint32_t i = 0; i < tris.size(); ++i) refs.push_back(PrimRef::make(PrimKind::Triangle, i));
    for (uint32_t i = 0; i < s.quads.size(); ++i) refs.push_back(PrimRef::make(PrimKind::Quad, i));
    for (uint32_t i = 0; i < s.spheres.size(); ++i)
        refs.push_back(PrimRef::make(PrimKind::Sphere, i));
    std::vector<Aabb> boxes(refs.size());
    tbb::parallel_for(size_t(0), refs.size(), [&](size_t i) {
        const PrimRef r = refs[i];
        switch (r.kind()) {
            case PrimKind::Triangle:
                boxes[i] = tris[r.index()].bounds();
                break;
            case PrimKind::Quad:
                boxes[i] = s.quads[r.index()].bounds();
                break;
            case PrimKind::Sphere:
                boxes[i] = s.spheres[r.index()].bounds();
                break;
        }
    });
    for (const auto& b : boxes) s.bounds.extend(b);
    auto t0 = std::chrono::steady_clock::now();
    BvhBuildOptions bopt = BvhBuildOptions::for_primitives(boxes.size());
    // Leaves chosen by the collapse in scenes made mostly of quads and spheres, which leaves
    // test one at a time, as its SAH costs them (the walls of a room then do not share a leaf).
    // Not where triangles dominate: they are tested four or eight at a time, which the costs do
    // not know, and meshes trace slower with such leaves.
    bopt.collapse_leaves = tris.size() < s.quads.size() + s.spheres.size();
    s.bvh = Bvh::build(boxes, bopt);
    s.bvh_build_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    boxes = {};
    // Primitives in leaf order, and the triangles too, in blocks of four: a leaf's triangles
    // then sit together in memory, pre-transposed for the four-wide test (lights are renumbered).
    // Only the placement is serial (a pass over the leaf order); the scattered reads and writes
    // run in parallel.
    const size_t n = refs.size();
    NT_CHECK(n < kTriangleLeaf);  // a leaf's first prim must not read as a triangle leaf
    s.prims.resize(n);
    tbb::parallel_for(size_t(0), n, [&](size_t i) { s.prims[i] = refs[s.bvh.order[i]]; });
    refs = {};
    UninitVector<uint32_t> slot_at(n);  // leaf slot -> triangle slot (triangles only)
    const std::vector<BvhLeafRef> leaves = s.bvh.leaves();
    const std::vector<uint8_t> lanes = place_triangle_runs(leaves, s.prims, slot_at);
    s.tri_blocks.resize(lanes.size());
    s.triangle_count = tris.size();
    tbb::parallel_for(
        tbb::blocked_range<size_t>(0, n, 1 << 12), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t i = r.begin(); i < r.end(); ++i) {
                PrimRef& p = s.prims[i];
                if (p.kind() != PrimKind::Triangle) continue;
                const uint32_t slot = slot_at[i];
                const Triangle& t = tris[p.index()];
                s.tri_blocks[slot >> 2].set(int(slot & 3u), t);  // lanes of a block: distinct
                p = PrimRef::make(PrimKind::Triangle, slot);
                if (t.light >= 0) s.lights[size_t(t.light)].prim = p;  // one light per triangle
            }
        });
    // Leaves of triangles only name their first slot (kTriangleLeaf): placed as one run, their
    // slots are consecutive.
    tbb::parallel_for(size_t(0), leaves.size(), [&](size_t k) {
        const BvhLeafRef& leaf = leaves[k];
        for (uint32_t i = leaf.first; i < leaf.first + leaf.count; ++i)
            if (s.prims[i].kind() != PrimKind::Triangle) return;
        s.bvh.set_leaf_first(leaf, kTriangleLeaf | slot_at[leaf.first]);
    });
    tris = {};
    slot_at = {};
    tbb::parallel_for(size_t(0), s.tri_blocks.size(), [&](size_t blk) {
        // Every block has a used lane: a run is moved on only past lanes of a block already
        // started.
        if (lanes[blk]) s.tri_blocks[blk].pad(lanes[blk]);
    });
    s.bvh.order = {};  // prims holds the leaf order now: 4 bytes per primitive saved
    return s;
}

namespace {
/// A primitive's PrimRef, two binary BVH nodes and the larger build temporaries (see below).
constexpr double kBytesPerPrimRef = sizeof(PrimRef) + 2.0 * 32.0 + 116.0;
}  // namespace

double RenderScene::bytes_per_triangle() {
    return sizeof(Triangle) + sizeof(TriangleShading) + kBytesPerPrimRef;
}

double RenderScene::estimate_build_bytes(const SceneDesc& desc, size_t* primitives) {
    double tris = 0, quads = 0, spheres = 0, shaded_vertices = 0;
    for (const auto& o : desc.objects)
        std::visit(Overloaded{
                       [&](const SphereShape&) { spheres += 1; },
                       [&](const QuadShape&) { quads += 1; },
                       [&](const TriangleShape&) { tris += 1; },
                       [&](const MeshShape& m) {
                           tris += double(m.data->indices.size() / 3);
                           if (mesh_attributes(*m.data))
                               shaded_vertices += double(m.data->positions.size());
                       },
                   },
                   o.shape);
    if (primitives) primitives[0] = size_t(tris + quads + spheres);
    // Per primitive: its record and PrimRef, at most two binary BVH nodes (leaves hold >= 1),
    // and the larger of the builder's temporaries (boxes, 32-byte build records, index arrays:
    // about 72 bytes) and the collapse's (boxes, index array and a 44-byte plan per binary
    // node: at most 116 bytes; the builder's records are freed by then). The triangle blocks in
    // leaf order (at most 96 bytes per triangle with padding, 50 in practice) and the slot map
    // (4 bytes per primitive) come after both, in that space.
    const double per_prim = kBytesPerPrimRef;
    return tris * bytes_per_triangle() + quads * (sizeof(Quad) + sizeof(QuadCorners) + per_prim) +
           spheres * (sizeof(Sphere) + per_prim) + shaded_vertices * double(kShadingVertexBytes) +
           double(desc.textures.size()) * 64.0;
}

Color RenderScene::mean_emission(const Triangle& t) const {
    const Emission em = emission(materials[t.material]);
    const Pbr* p = std::get_if<Pbr>(&materials[t.material]);
    if (!p || p->textures < 0 || !pbr_textures[size_t(p->textures)].emissive.bound())
        return em.radiance;
    const TextureBinding& b = pbr_textures[size_t(p->textures)].emissive;
    const Texture& tex = *textures[size_t(b.texture)];
    SurfacePoint sp;
    sp.material = t.material;
    sp.shading = t.shading;
    if (t.shading >= 0) sp.attrs = tri_shading[size_t(t.shading)].flags;
    // The triangle's area in texels (texture coordinates after the binding's transform).
    auto uv_at = [&](Vec2 bary) {
        sp.uv = bary;
        return binding_uv(b, attributes(sp));
    };
    auto texel = [&](Vec2 bary) {
        const Vec2 uv = uv_at(bary);
        return Vec2(uv.x * float(tex.width), uv.y * float(tex.height));
    };
    const Vec2 t0 = texel(Vec2(0.f)), t1 = texel(Vec2(1.f, 0.f)), t2 = texel(Vec2(0.f, 1.f));
    const float texels =
        0.5f * std::abs((t1.x - t0.x) * (t2.y - t0.y) - (t2.x - t0.x) * (t1.y - t0.y));
    // 16 points, each reading a texel that covers a sixteenth of the triangle: the mip level
    // of that size averages what lies between them.
    constexpr int kGrid = 4;
    constexpr float kPoints = kGrid * kGrid;
    const float lod =
        std::isfinite(texels) && texels > kPoints ? 0.5f * std::log2(texels / kPoints) : 0.f;
    Color sum(0.f);
    for (int i = 0; i < kGrid; ++i)
        for (int j = 0; j < kGrid; ++j) {
            const Vec2 u((float(i) + 0.5f) / kGrid, (float(j) + 0.5f) / kGrid);
            sum += Color(tex.lookup(uv_at(sample_uniform_triangle(u)), lod));
        }
    return p->emissive * sum / kPoints;
}

size_t RenderScene::memory_bytes() const {
    return tri_blocks.size() * sizeof(TriangleBlock) +
           quads.size() * (sizeof(Quad) + sizeof(QuadCorners)) + spheres.size() * sizeof(Sphere) +
           prims.size() * sizeof(PrimRef) + tri_shading.size() * sizeof(TriangleShading) +
           vertices.normal.size() * sizeof(Vec3) + vertices.tangent.size() * sizeof(Vec4) +
           vertices.uv0.size() * sizeof(Vec2) + vertices.uv1.size() * sizeof(Vec2) +
           vertices.color.size() * sizeof(Vec4) + bvh.memory_bytes() +
           lights.size() * sizeof(Light);
}

}  // namespace ntraycer
