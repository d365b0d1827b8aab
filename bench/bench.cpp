// ntraycer_bench: traces rays against a triangle mesh with the project's BVH and prints build
// time and Mrays/s (closest hit and any hit, 1 thread and all threads). Inputs in the NTMESH1 /
// NTRAYS1 formats, or a procedural mesh and ray set; per-ray results in NTHITS1 for comparison
// with other tracers, ray by ray.
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "ntformats.h"
#ifdef NT_HAVE_EMBREE
#include "embree_backend.h"
#endif
#include "ntraycer/accel/bvh.h"
#include "ntraycer/core/frame.h"
#include "ntraycer/core/inline.h"
#include "ntraycer/core/rng.h"
#include "ntraycer/core/sampling.h"
#include "ntraycer/core/spawn.h"
#include "ntraycer/core/uninit_vector.h"
#include "ntraycer/geometry/triangle.h"
#include "ntraycer/geometry/triangle4.h"
#include "ntraycer/io/scene_load.h"
#include "ntraycer/render/renderer.h"
#include "ntraycer/scene/features.h"
#include "ntraycer/scene/render_scene.h"

using namespace ntraycer;
using Clock = std::chrono::steady_clock;

namespace {

// A bumpy sphere: a UV grid of about n triangles with a smooth radial displacement.
ntbench::Mesh procedural_mesh(uint64_t n) {
    int nu = std::max(4, int(std::sqrt(double(n) / 2.0) * 1.4142)),
        nv = std::max(3, int(double(n) / (2.0 * nu)));
    ntbench::Mesh m;
    for (int j = 0; j <= nv; ++j)
        for (int i = 0; i <= nu; ++i) {
            double th = M_PI * j / nv, ph = 2 * M_PI * i / nu;
            double r = 1.0 + 0.08 * std::sin(7 * th) * std::cos(9 * ph) +
                       0.03 * std::sin(31 * ph + 5 * th);
            m.positions.push_back({float(r * std::sin(th) * std::cos(ph)), float(r * std::cos(th)),
                                   float(r * std::sin(th) * std::sin(ph))});
        }
    auto id = [&](int i, int j) { return uint32_t(j * (nu + 1) + i); };
    for (int j = 0; j < nv; ++j)
        for (int i = 0; i < nu; ++i) {
            m.triangles.push_back({id(i, j), id(i, j + 1), id(i + 1, j + 1)});
            m.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i + 1, j)});
        }
    return m;
}

// Rays from a shell around the mesh: 3/4 aimed inside the unit ball, 1/4 random directions;
// every 8th ray has a short tfar so interval handling is exercised.
std::vector<ntbench::RayRec> procedural_rays(uint64_t n, uint64_t seed) {
    Rng rng(seed);
    std::vector<ntbench::RayRec> rays(n);
    auto unit = [&] {
        float z = 1 - 2 * rng.next_float(), r = std::sqrt(std::max(0.f, 1 - z * z)),
              p = 2 * kPi * rng.next_float();
        return Vec3(r * std::cos(p), r * std::sin(p), z);
    };
    for (uint64_t i = 0; i < n; ++i) {
        Vec3 o = 3.f * unit();
        Vec3 d = (i % 4 != 3) ? (0.8f * rng.next_float() * unit() - o) : unit();
        float tfar = (i % 8 == 5) ? 0.5f : kInfinity;
        rays[i] = {{o.x, o.y, o.z}, {d.x, d.y, d.z}, 0.f, tfar};
    }
    return rays;
}

/// Random small triangles ("foliage") inside the ball of radius 1.1: edges about 0.02.
void add_foliage(ntbench::Mesh& m, uint64_t n, uint64_t seed) {
    Rng rng(seed * 7919 + 3);
    auto u = [&] { return 2.f * rng.next_float() - 1.f; };
    for (uint64_t k = 0; k < n; ++k) {
        Vec3 c;
        do c = Vec3(u(), u(), u()) * 1.1f;
        while (glm::length(c) > 1.1f);
        uint32_t base = uint32_t(m.positions.size());
        for (int v = 0; v < 3; ++v) {
            Vec3 p = c + 0.02f * Vec3(u(), u(), u());
            m.positions.push_back({p.x, p.y, p.z});
        }
        m.triangles.push_back({base, base + 1, base + 2});
    }
}

struct Tracer {
    std::vector<Triangle> tris;   // in BVH leaf order
    std::vector<uint32_t> ids;    // leaf slot -> original primID
    std::vector<Triangle> by_id;  // original order (for ray generation)
    Bvh bvh;
    // The renderer's layout (default; --leaf-layout blocks): the triangles in 192-byte blocks
    // of four (TriangleBlock), each leaf's run placed by triangle_run_start, the leaves' slots in
    // `bvh` renumbered to the padded slots. Empty for --leaf-layout triangles (tris, ids).
    // A block's per-triangle index, which the renderer uses for the material, holds the
    // triangle's primID here: the hit's primID is then read from the cache line its test
    // loaded, as Embree reads it from its leaf, instead of from a table of slots (a cache miss
    // per hit ray). Resized without zeroing (every lane is written by make_blocks' leaf loop or
    // its padding).
    UninitVector<TriangleBlock> blocks;
    /// The blocks from the triangles in their original order and bvh.order (then freed).
    void make_blocks(const std::vector<Triangle>& by_prim) {
        const std::vector<BvhLeafRef> leaves = bvh.leaves();
        std::vector<uint32_t> at(leaves.size());
        size_t cur = 0;
        for (size_t k = 0; k < leaves.size(); ++k) {
            cur = triangle_run_start(cur, leaves[k].count);
            at[k] = uint32_t(cur);
            cur += leaves[k].count;
        }
        blocks.resize((cur + 3) / 4);
        std::vector<uint8_t> used(blocks.size() * 4, 0);  // per slot, whether a leaf uses it
        // Leaves sharing a block write different lanes.
        tbb::parallel_for(size_t(0), leaves.size(), [&](size_t k) {
            const BvhLeafRef& leaf = leaves[k];
            bvh.wide[leaf.node].child[leaf.c] = at[k];
            for (uint32_t j = 0; j < leaf.count; ++j) {
                const uint32_t s = at[k] + j, id = bvh.order[leaf.first + j];
                blocks[s / 4].set(int(s % 4), by_prim[id]);
                blocks[s / 4].material[s % 4] = id;
                used[s] = 1;
            }
        });
        tbb::parallel_for(size_t(0), blocks.size(), [&](size_t b) {
            int lanes = 0;
            for (int l = 0; l < 4; ++l) lanes |= used[4 * b + size_t(l)] << l;
            blocks[b].pad(lanes);
        });
        bvh.order = {};
    }

    static Ray to_ray(const ntbench::RayRec& r) {
        // Valid hits satisfy tnear <= t <= tfar; the intersectors accept (tmin, tmax]. (The
        // bit step, not the libm call std::nextafter, which is slow on this path.)
        return Ray{Vec3(r.o[0], r.o[1], r.o[2]), Vec3(r.d[0], r.d[1], r.d[2]),
                   next_float_down(r.tnear), r.tfar};
    }
    void closest(const ntbench::RayRec& rec, ntbench::HitRec& out) const {
        blocks.empty() ? closest_in<false>(rec, out) : closest_in<true>(rec, out);
    }
    void any(const ntbench::RayRec& rec, ntbench::HitRec& out) const {
        blocks.empty() ? any_in<false>(rec, out) : any_in<true>(rec, out);
    }
    /// Calls group(hit4, first slot of the group) for each group test of leaf slots [b, e) that
    /// hits, in the layout chosen (with AnyHit, only for the first); returns whether any did.
    template <bool AnyHit, bool Blocks, typename Isa, typename Group>
    NT_ALWAYS_INLINE bool leaf_groups(Isa isa, uint32_t b, uint32_t e, const ShearedRay& sr,
                                      const Ray& r, Group&& group) const {
        if constexpr (Blocks) {
            return intersect_triangle_slots<AnyHit>(isa, blocks.data(), b, e, sr, r,
                                                    group);  // the renderer's loop
        } else {
            bool any = false;
            for (uint32_t i = b; i < e; i += 4) {
                const Hit4 h4 =
                    intersect_triangles4<AnyHit>(&tris[i], int(std::min(e - i, 4u)), sr, r);
                if (h4.lane >= 0) {
                    group(h4, i);
                    any = true;
                    if constexpr (AnyHit) return true;
                }
            }
            return any;
        }
    }
    template <bool Blocks>
    void closest_in(const ntbench::RayRec& rec, ntbench::HitRec& out) const {
        Ray ray = to_ray(rec);
        Hit h;
        uint32_t slot = 0xFFFFFFFFu;
        const ShearedRay sr(ray);
        bool hit = bvh.traverse<false>(
            ray, [&](auto isa, uint32_t b, uint32_t e, Ray& r) NT_ALWAYS_INLINE {
                return leaf_groups<false, Blocks>(
                    isa, b, e, sr, r, [&](const Hit4& h4, uint32_t base) NT_ALWAYS_INLINE {
                        r.tmax = h.t = h4.t;
                        slot = base + uint32_t(h4.lane);
                    });
            });
        out.flags = (out.flags & ~1u) | (hit ? 1u : 0u);
        out.t = hit ? h.t : kInfinity;
        out.prim = !hit ? 0xFFFFFFFFu : Blocks ? blocks[slot / 4].material[slot % 4] : ids[slot];
    }
    template <bool Blocks>
    void any_in(const ntbench::RayRec& rec, ntbench::HitRec& out) const {
        Ray ray = to_ray(rec);
        const ShearedRay sr(ray);
        bool occ =
            bvh.traverse<true>(ray, [&](auto isa, uint32_t b, uint32_t e, Ray& r) NT_ALWAYS_INLINE {
                return leaf_groups<true, Blocks>(isa, b, e, sr, r,
                                                 [](const Hit4&, uint32_t) NT_ALWAYS_INLINE {});
            });
        out.flags = (out.flags & ~2u) | (occ ? 2u : 0u);
    }
};

/// Primary rays of a pinhole camera at (0, 0, 3.2) looking at the origin, 45 degree field of view,
/// one jittered ray per cell of a square grid.
std::vector<ntbench::RayRec> primary_rays(uint64_t n, uint64_t seed) {
    Rng rng(seed);
    int side = std::max(1, int(std::ceil(std::sqrt(double(n)))));
    float tan_half = std::tan(0.5f * 45.f * kPi / 180.f);
    std::vector<ntbench::RayRec> rays;
    rays.reserve(n);
    for (uint64_t i = 0; i < n; ++i) {
        int x = int(i % uint64_t(side)), y = int(i / uint64_t(side));
        float sx = (2.f * (float(x) + rng.next_float()) / float(side) - 1.f) * tan_half;
        float sy = (1.f - 2.f * (float(y) + rng.next_float()) / float(side)) * tan_half;
        rays.push_back({{0.f, 0.f, 3.2f}, {sx, sy, -1.f}, 0.f, kInfinity});
    }
    return rays;
}

/// Incoherent rays: cosine-distributed bounce rays leaving the surface points that primary rays
/// hit (on the side the primary ray came from), as a path tracer's second bounce sees them.
std::vector<ntbench::RayRec> bounce_rays(const struct Tracer& tr, uint64_t n, uint64_t seed);

/// Import benchmark: load a model or scene file, flatten it, build the BVH; print the phases.
int bench_model(const std::string& path, int threads) {
    auto t0 = Clock::now();
    SceneDesc d = load_scene_file(path);
    double load_ms = 1e3 * std::chrono::duration<double>(Clock::now() - t0).count();
    RenderScene s;
    auto t1 = Clock::now();
    tbb::task_arena(threads).execute([&] { s = RenderScene::build(d); });
    double build_ms = 1e3 * std::chrono::duration<double>(Clock::now() - t1).count();
    double total_ms = load_ms + build_ms;
    size_t tris = std::max<size_t>(1, s.triangle_count);
    std::printf("model %s: %zu triangles, %zu quads, %zu spheres\n", path.c_str(), s.triangle_count,
                s.quads.size(), s.spheres.size());
    std::printf(
        "load %.0f ms, flatten %.0f ms, bvh build %.0f ms (%d threads), load+flatten+bvh %.0f ms\n",
        load_ms, build_ms - 1e3 * s.bvh_build_seconds, 1e3 * s.bvh_build_seconds, threads,
        total_ms);
    std::printf(
        "render-ready memory %.1f MiB = %.1f bytes per triangle (triangles %.1f B with block "
        "padding, "
        "shading data %zu B, BVH nodes)\n",
        double(s.memory_bytes()) / (1 << 20), double(s.memory_bytes()) / double(tris),
        double(s.tri_blocks.size() * sizeof(TriangleBlock)) / double(tris),
        sizeof(TriangleShading));
    return 0;
}

/// Kernel benchmark: each scene rendered by its specialised and by the generic kernel,
/// alternating, `reps` times each at `spp` samples; prints the best times and their ratio.
int bench_kernels(const std::vector<std::string>& scenes, int spp, int reps, int threads) {
    std::printf("%-28s %-52s %10s %10s %8s\n", "scene", "specialised kernel", "spec s", "generic s",
                "gen/spec");
    for (const auto& path : scenes) {
        SceneDesc d = load_scene_file(path);
        RenderScene s;
        tbb::task_arena(threads).execute([&] { s = RenderScene::build(d); });
        RenderOptions opt;
        opt.width = d.render.width;
        opt.height = d.render.height;
        opt.spp = spp;
        opt.max_depth = d.render.max_depth;
        opt.seed = d.render.seed;
        opt.integrator = d.render.integrator;
        opt.threads = threads;
        opt.effects = d.effects;
        Camera cam(d.camera, opt.width, opt.height);
        double best[2] = {1e30, 1e30};
        RenderStats st[2];
        for (int r = 0; r < reps; ++r)
            for (int g = 0; g < 2; ++g) {
                opt.specialise = g != 1;
                render(s, cam, opt, st[g]);
                best[g] = std::min(best[g], st[g].seconds);
            }
        std::string kernel =
            kernel_description(opt.integrator, !s.lights.empty(), false).substr(0, 52);
        std::printf("%-28s %-52s %10.3f %10.3f %8.3f\n",
                    std::filesystem::path(path).filename().c_str(), kernel.c_str(), best[0],
                    best[1], best[1] / best[0]);
    }
    return 0;
}

std::vector<ntbench::RayRec> bounce_rays(const Tracer& tr, uint64_t n, uint64_t seed) {
    Rng rng(seed + 101);
    std::vector<ntbench::RayRec> out;
    out.reserve(n);
    for (uint64_t round = 0; out.size() < n && round < 64; ++round) {
        std::vector<ntbench::RayRec> prim = primary_rays(n, seed + round);
        for (const auto& r : prim) {
            ntbench::HitRec h{0, kInfinity, 0xFFFFFFFFu};
            tr.closest(r, h);
            if (!(h.flags & 1u)) continue;
            const Triangle* tri = &tr.by_id[h.prim];
            Vec3 o(r.o[0], r.o[1], r.o[2]), d(r.d[0], r.d[1], r.d[2]);
            Vec3 p = o + h.t * d;
            Vec3 ng = glm::normalize(glm::cross(tri->p1 - tri->p0, tri->p2 - tri->p0));
            if (glm::dot(ng, d) > 0.f) ng = -ng;
            Frame f = Frame::from_z(ng);
            Vec3 w = f.to_world(sample_cosine_hemisphere(Vec2(rng.next_float(), rng.next_float())));
            Vec3 q = p + 1e-4f * ng;
            out.push_back({{q.x, q.y, q.z}, {w.x, w.y, w.z}, 0.f, kInfinity});
            if (out.size() == n) break;
        }
    }
    return out;
}

template <typename F>
double timed(int threads, size_t n, F&& f) {
    auto t0 = Clock::now();
    tbb::task_arena(threads).execute([&] {
        tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 1024),
                          [&](const tbb::blocked_range<size_t>& r) {
                              for (size_t i = r.begin(); i != r.end(); ++i) f(i);
                          });
    });
    return std::chrono::duration<double>(Clock::now() - t0).count();
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"ntraycer_bench: BVH build and traversal speed on a triangle mesh"};
    std::string mesh_path, rays_path, out_path, embree_out_path, save_mesh, save_rays;
    uint64_t ntri = 1000000, nrays = 1000000, seed = 1;
    int threads = tbb::info::default_concurrency();
    app.add_option("--mesh", mesh_path, "NTMESH1 input (default: procedural bumpy sphere)");
    app.add_option("--rays", rays_path, "NTRAYS1 input (default: procedural rays)");
    app.add_option("--out", out_path, "Write per-ray results as NTHITS1");
    app.add_option("--embree-out", embree_out_path,
                   "With --embree, write Embree's per-ray results as NTHITS1");
    app.add_option("--triangles", ntri, "Procedural mesh size")
        ->check(CLI::Range(uint64_t(2), uint64_t(1) << 28));
    app.add_option("--ray-count", nrays, "Procedural ray count")
        ->check(CLI::Range(uint64_t(1), uint64_t(1) << 30));
    app.add_option("--seed", seed, "Procedural ray seed");
    app.add_option("--threads", threads, "Threads for the parallel runs")
        ->check(CLI::Range(1, 4096));
    std::string ray_kind = "shell", embree_quality = "medium";
    double foliage = 0.0;
    bool embree = false, renderer = false, embree_tree = false, embree_robust_too = false;
    app.add_option(
           "--ray-kind", ray_kind,
           "Procedural rays: shell (from a shell around the mesh), primary (pinhole camera), "
           "incoherent (cosine bounce rays from the surface points primary rays hit)")
        ->check(CLI::IsMember({"shell", "primary", "incoherent"}));
    app.add_option(
           "--foliage", foliage,
           "Fraction of the procedural triangles that are random small triangles ('foliage')")
        ->check(CLI::Range(0.0, 1.0));
    app.add_flag(
        "--renderer", renderer,
        "Also trace the same rays through the renderer's own queries (RenderScene::intersect and "
        "occluded, on a scene flattened from the mesh) and print their speed and agreement");
    CLI::Option* embree_opt = app.add_flag(
        "--embree", embree,
        "Also trace the same rays with Embree (when built with libembree-dev) and print "
        "ratios and a ray-by-ray agreement count");
    app.add_flag(
           "--embree-robust-too", embree_robust_too,
           "With --embree, also trace with a second Embree scene in its robust mode "
           "(RTC_SCENE_FLAG_ROBUST), timed in the same rounds: prints what robustness costs Embree "
           "and ours / robust Embree, measured in one process")
        ->needs(embree_opt);
    app.add_flag(
        "--embree-tree", embree_tree,
        "Trace with our traversal over a tree from Embree's SAH builder (rtcBuildBVH, MEDIUM, "
        "8 children, leaves of up to 8 costed in groups of 8) instead of ours (when built with "
        "libembree-dev): the same traversal and leaves on either tree");
    std::string leaf_layout = "blocks";
    app.add_option(
           "--leaf-layout", leaf_layout,
           "Leaf triangles as the renderer stores them, in pre-transposed blocks of four (blocks, "
           "the default), or as 48-byte Triangle records in leaf order (triangles, the layout "
           "before 2026-12-17; same per-ray results)")
        ->check(CLI::IsMember({"triangles", "blocks"}));
    int repeats = 1;
    app.add_option(
           "--repeats", repeats,
           "Time each traversal this many times, ours and Embree's alternating, and print medians; "
           "with --embree, build both BVHs this many times too (alternating, in alternating order)")
        ->check(CLI::Range(1, 100));
    app.add_option("--embree-quality", embree_quality, "Embree build quality")
        ->check(CLI::IsMember({"low", "medium", "high"}));
    app.add_option("--save-mesh", save_mesh, "Also write the mesh used as NTMESH1");
    app.add_option("--save-rays", save_rays, "Also write the rays used as NTRAYS1");
    std::string model;
    std::vector<std::string> kernel_scenes;
    int kernel_spp = 8, kernel_reps = 3;
    app.add_option("--kernels", kernel_scenes,
                   "Kernel benchmark: specialised vs generic render time per scene");
    app.add_option("--kernel-spp", kernel_spp, "Samples per pixel for --kernels")
        ->check(CLI::Range(1, 1 << 20));
    app.add_option("--kernel-reps", kernel_reps, "Repetitions for --kernels (best time is kept)")
        ->check(CLI::Range(1, 100));
    app.add_option(
        "--model", model,
        "Import benchmark: time loading this .glb/.gltf/.obj/.json and building its BVH");
    CLI11_PARSE(app, argc, argv);
    try {
        if (!model.empty()) return bench_model(model, threads);
        if (!kernel_scenes.empty())
            return bench_kernels(kernel_scenes, kernel_spp, kernel_reps, threads);
#ifndef NT_HAVE_EMBREE
        if (embree || embree_tree) {
            std::fprintf(stderr,
                         "ntraycer_bench: built without Embree (install libembree-dev "
                         "and reconfigure)\n");
            return 2;
        }
#endif
        ntbench::Mesh mesh;
        if (mesh_path.empty()) {
            uint64_t nfol = uint64_t(double(ntri) * foliage);
            mesh = procedural_mesh(ntri - nfol);
            add_foliage(mesh, nfol, seed);
        } else {
            mesh = ntbench::read_mesh(mesh_path);
        }
        if (!save_mesh.empty()) ntbench::write_mesh(save_mesh, mesh);

        // Build (timed on all threads): boxes -> BVH -> triangles permuted into leaf order.
        auto P = [&](uint32_t k) {
            auto& p = mesh.positions[k];
            return Vec3(p[0], p[1], p[2]);
        };
        std::vector<Triangle> tris;
        Tracer tr;
        auto build_ours = [&] {
            tr = Tracer();
            tris.assign(mesh.triangles.size(), Triangle{});
            auto t0 = Clock::now();
            tbb::task_arena(threads).execute([&] {
                std::vector<Aabb> boxes(tris.size());
                tbb::parallel_for(size_t(0), tris.size(), [&](size_t i) {
                    auto& t = mesh.triangles[i];
                    tris[i] = Triangle{P(t[0]), P(t[1]), P(t[2])};
                    boxes[i] = tris[i].bounds();
                });
#ifdef NT_HAVE_EMBREE
                if (embree_tree)  // leaves costed and capped as our large-scene tree's
                    tr.bvh = ntbench::embree_built_bvh(boxes, threads, 8, 8, 1.f, 1.f);
                else
#endif
                    tr.bvh = Bvh::build(boxes, BvhBuildOptions::for_primitives(boxes.size()));
            });
            tbb::task_arena(threads).execute([&] {
                if (leaf_layout == "blocks") {
                    tr.make_blocks(tris);
                    return;
                }
                tr.tris.resize(tris.size());
                tbb::parallel_for(size_t(0), tris.size(),
                                  [&](size_t i) { tr.tris[i] = tris[tr.bvh.order[i]]; });
                tr.ids = std::move(tr.bvh.order);  // the leaf order is kept once, as the ids
                tr.bvh.order = {};
            });
            return 1e3 * std::chrono::duration<double>(Clock::now() - t0).count();
        };
        // Builds are timed `repeats` times too, alternating with Embree's and in alternating
        // order (ours first in even rounds): on a virtual machine the first touch of memory the
        // host has reclaimed is slow, so a build that runs right after another one's memory was
        // freed is faster; alternating gives both the same share.
        std::vector<double> our_build, em_build, build_ratio;
#ifdef NT_HAVE_EMBREE
        std::unique_ptr<ntbench::EmbreeTracer> em;
        auto build_embree = [&] {
            em.reset();
            em = std::make_unique<ntbench::EmbreeTracer>(mesh, threads, embree_quality);
            em_build.push_back(em->build_ms());
        };
        // The robust scene is built once (its build time is not compared).
        std::unique_ptr<ntbench::EmbreeTracer> emr;
        if (embree && embree_robust_too)
            emr = std::make_unique<ntbench::EmbreeTracer>(mesh, threads, embree_quality, true);
#endif
        for (int rep = 0; rep < (embree ? repeats : 1); ++rep) {
#ifdef NT_HAVE_EMBREE
            if (embree && rep % 2 == 1) build_embree();
#endif
            our_build.push_back(build_ours());
#ifdef NT_HAVE_EMBREE
            if (embree && rep % 2 == 0) build_embree();
            if (embree) build_ratio.push_back(our_build.back() / em_build.back());
#endif
        }
        auto median = [](std::vector<double> v) {
            std::sort(v.begin(), v.end());
            const size_t m = v.size() / 2;
            return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
        };
        [[maybe_unused]] auto low = [](const std::vector<double>& v) {
            return *std::min_element(v.begin(), v.end());
        };
        [[maybe_unused]] auto high = [](const std::vector<double>& v) {
            return *std::max_element(v.begin(), v.end());
        };
        const double build_ms = median(our_build);
        tr.by_id = std::move(tris);
        // --renderer: the mesh flattened as the renderer flattens a scene (untimed).
        std::unique_ptr<RenderScene> rs;
        if (renderer) {
            auto md = std::make_shared<MeshData>();
            for (uint32_t k = 0; k < mesh.positions.size(); ++k) md->positions.push_back(P(k));
            for (const auto& t : mesh.triangles)
                md->indices.insert(md->indices.end(), t.begin(), t.end());
            SceneDesc desc;
            desc.materials.push_back({"mesh", "", Lambertian{}});
            ObjectDesc o;
            o.shape = MeshShape{md};
            desc.objects.push_back(o);
            tbb::task_arena(threads).execute(
                [&] { rs = std::make_unique<RenderScene>(RenderScene::build(desc)); });
        }
        std::vector<ntbench::RayRec> rays = !rays_path.empty()      ? ntbench::read_rays(rays_path)
                                            : ray_kind == "primary" ? primary_rays(nrays, seed)
                                            : ray_kind == "incoherent"
                                                ? bounce_rays(tr, nrays, seed)
                                                : procedural_rays(nrays, seed);
        if (!save_rays.empty()) ntbench::write_rays(save_rays, rays);
        std::printf("mesh: %zu vertices, %zu triangles; rays: %zu (%s)\n", mesh.positions.size(),
                    mesh.triangles.size(), rays.size(),
                    rays_path.empty() ? ray_kind.c_str() : rays_path.c_str());
        const double our_bytes =
            tr.blocks.empty()
                ? double(tr.bvh.memory_bytes() + tr.tris.size() * sizeof(Triangle) +
                         tr.ids.size() * sizeof(uint32_t))
                : double(tr.bvh.memory_bytes() + tr.blocks.size() * sizeof(TriangleBlock));
        std::printf(
            "bvh build: %.1f ms on %d threads (%zu 8-wide nodes, depth %d, %.1f MiB; %.1f bytes "
            "per triangle with the triangles)\n",
            build_ms, threads, tr.bvh.wide.size(), tr.bvh.depth(),
            double(tr.bvh.memory_bytes()) / (1 << 20),
            our_bytes / double(std::max<size_t>(1, mesh.triangles.size())));

        std::vector<ntbench::HitRec> hits(rays.size(), ntbench::HitRec{0, kInfinity, 0xFFFFFFFFu});
        const double mr = double(rays.size()) / 1e6;
        size_t embree_other = 0;  // disagreements with Embree that are not ties
        bool renderer_differs =
            false;  // --renderer: RenderScene disagrees with the tracer on a ray
#ifdef NT_HAVE_EMBREE
        std::vector<ntbench::HitRec> ehits, rhits;  // Embree's default and robust scenes' results
        if (embree) {
            ehits.assign(rays.size(), ntbench::HitRec{0, kInfinity, 0xFFFFFFFFu});
            if (emr) rhits = ehits;
            std::printf(
                "embree build (%s): %.1f ms on %d threads, %.1f MiB (%.1f bytes per "
                "triangle); ours / embree build time %.2f",
                embree_quality.c_str(), median(em_build), threads, em->memory_bytes() / (1 << 20),
                em->memory_bytes() / double(std::max<size_t>(1, mesh.triangles.size())),
                median(build_ratio));
            if (repeats > 1)
                std::printf(" (medians of %d alternating builds; ratios %.2f-%.2f)", repeats,
                            low(build_ratio), high(build_ratio));
            std::printf("\n");
        }
#endif
        // Each timing is repeated `repeats` times, ours and Embree's alternating, and the
        // medians are printed (with the ratios' median over the rounds): a disturbance of a
        // shared machine then hits both tracers, not one.
        // The renderer's results per ray: hit or not and t (closest), blocked or not (any).
        std::vector<float> rs_t(rs ? rays.size() : 0);
        std::vector<uint8_t> rs_occ(rs ? rays.size() : 0);
        for (int th : {1, threads}) {
            std::vector<double> tc, ta, sc, sa;
#ifdef NT_HAVE_EMBREE
            std::vector<double> ec, ea, rc, ra;
            std::vector<double> bc, ba, cost_c, cost_a, vs_c, vs_a;  // the robust scene's
#endif
            for (int rep = 0; rep < repeats; ++rep) {
                tc.push_back(
                    timed(th, rays.size(), [&](size_t i) { tr.closest(rays[i], hits[i]); }));
                ta.push_back(timed(th, rays.size(), [&](size_t i) { tr.any(rays[i], hits[i]); }));
                if (rs) {
                    sc.push_back(timed(th, rays.size(), [&](size_t i) {
                        Ray r = Tracer::to_ray(rays[i]);
                        Hit h;
                        rs_t[i] = rs->intersect(r, h) ? h.t : kInfinity;
                    }));
                    sa.push_back(timed(th, rays.size(), [&](size_t i) {
                        rs_occ[i] = rs->occluded(Tracer::to_ray(rays[i]));
                    }));
                }
#ifdef NT_HAVE_EMBREE
                if (em) {
                    ec.push_back(
                        timed(th, rays.size(), [&](size_t i) { em->closest(rays[i], ehits[i]); }));
                    ea.push_back(
                        timed(th, rays.size(), [&](size_t i) { em->any(rays[i], ehits[i]); }));
                    rc.push_back(ec.back() / tc.back());
                    ra.push_back(ea.back() / ta.back());
                }
                if (emr) {
                    bc.push_back(
                        timed(th, rays.size(), [&](size_t i) { emr->closest(rays[i], rhits[i]); }));
                    ba.push_back(
                        timed(th, rays.size(), [&](size_t i) { emr->any(rays[i], rhits[i]); }));
                    cost_c.push_back(ec.back() / bc.back());  // robust speed / default speed
                    cost_a.push_back(ea.back() / ba.back());
                    vs_c.push_back(bc.back() / tc.back());  // ours / robust
                    vs_a.push_back(ba.back() / ta.back());
                }
#endif
            }
            const char* of = repeats > 1 ? " (medians of the rounds)" : "";
            std::printf("threads %d: closest hit %.2f Mrays/s, any hit %.2f Mrays/s%s\n", th,
                        mr / median(tc), mr / median(ta), of);
            if (rs)
                std::printf(
                    "threads %d: renderer (RenderScene::intersect, occluded) closest hit %.2f "
                    "Mrays/s, "
                    "any hit %.2f Mrays/s%s\n",
                    th, mr / median(sc), mr / median(sa), of);
#ifdef NT_HAVE_EMBREE
            if (em) {
                std::printf(
                    "threads %d: embree closest %.2f Mrays/s, any %.2f Mrays/s; "
                    "ours / embree: closest %.2f, any %.2f",
                    th, mr / median(ec), mr / median(ea), median(rc), median(ra));
                if (repeats > 1)
                    std::printf(" (%d rounds: closest %.2f-%.2f, any %.2f-%.2f)", repeats, low(rc),
                                high(rc), low(ra), high(ra));
                std::printf("\n");
            }
            if (emr) {
                std::printf(
                    "threads %d: robust embree closest %.2f Mrays/s, any %.2f Mrays/s; robust / "
                    "default "
                    "embree: closest %.2f, any %.2f; ours / robust embree: closest %.2f, any %.2f",
                    th, mr / median(bc), mr / median(ba), median(cost_c), median(cost_a),
                    median(vs_c), median(vs_a));
                if (repeats > 1)
                    std::printf(
                        " (%d rounds: robust / default %.2f-%.2f and %.2f-%.2f, ours / robust "
                        "%.2f-%.2f "
                        "and %.2f-%.2f)",
                        repeats, low(cost_c), high(cost_c), low(cost_a), high(cost_a), low(vs_c),
                        high(vs_c), low(vs_a), high(vs_a));
                std::printf("\n");
            }
#endif
            if (th == threads) break;
        }
#ifdef NT_HAVE_EMBREE
        // Ray by ray: same hit/miss, same primitive, t within 1e-4 relative; a different primitive
        // at the same t (within 1e-4) is an edge or vertex tie, counted apart. Returns the number
        // of other disagreements.
        auto agreement = [&](const char* name, const std::vector<ntbench::HitRec>& eh) {
            size_t agree = 0, ties = 0, occl_agree = 0;
            std::vector<size_t> bad;
            for (size_t i = 0; i < rays.size(); ++i) {
                const auto &a = hits[i], &b = eh[i];
                bool ha = a.flags & 1u, hb = b.flags & 1u;
                occl_agree += ((a.flags & 2u) != 0) == ((b.flags & 2u) != 0);
                bool same_t =
                    ha && hb && std::abs(a.t - b.t) <= 1e-4f * std::max(std::abs(b.t), 1e-3f);
                if (ha == hb && (!ha || (a.prim == b.prim && same_t)))
                    ++agree;
                else if (same_t)
                    ++ties;
                else if (bad.size() < 5)
                    bad.push_back(i);
            }
            const size_t other = rays.size() - agree - ties;
            std::printf(
                "agreement with %s: %zu of %zu rays identical, %zu ties (other "
                "primitive at the same t), %zu other; any hit agrees on %zu\n",
                name, agree, rays.size(), ties, other, occl_agree);
            for (size_t i : bad)
                std::printf("  ray %zu: ours hit=%u t=%.9g prim=%u, %s hit=%u t=%.9g prim=%u\n", i,
                            hits[i].flags & 1u, hits[i].t, hits[i].prim, name, eh[i].flags & 1u,
                            eh[i].t, eh[i].prim);
            return other;
        };
        if (em) embree_other = agreement("embree", ehits);
        if (emr) embree_other = std::max(embree_other, agreement("robust embree", rhits));
#endif
        if (rs) {
            // The same triangles, tree and test: the same t on every ray, bit for bit.
            size_t same = 0;
            for (size_t i = 0; i < rays.size(); ++i)
                same += (hits[i].flags & 1u ? hits[i].t : kInfinity) == rs_t[i] &&
                        ((hits[i].flags & 2u) != 0) == (rs_occ[i] != 0);
            std::printf(
                "renderer agrees with the bench's tracer (hit, t, blocked) on %zu of %zu rays\n",
                same, rays.size());
            renderer_differs = same != rays.size();
        }
        size_t nhit = 0, inconsistent = 0;
        for (const auto& h : hits) {
            nhit += h.flags & 1u;
            inconsistent += ((h.flags & 1u) != 0) != ((h.flags & 2u) != 0);
        }
        std::printf("hits: %zu of %zu rays (%.1f%%); closest/any disagreements: %zu\n", nhit,
                    rays.size(), 100.0 * double(nhit) / double(rays.size()), inconsistent);
        if (!out_path.empty()) ntbench::write_hits(out_path, hits);
#ifdef NT_HAVE_EMBREE
        if (em && !embree_out_path.empty()) ntbench::write_hits(embree_out_path, ehits);
#endif
        return inconsistent == 0 && embree_other * 10000 <= rays.size() && !renderer_differs ? 0
                                                                                             : 1;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "ntraycer_bench: error: %s\n", e.what());
        return 1;
    }
}
