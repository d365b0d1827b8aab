// BVH: closest and any hit agree with brute force on random rays over random scenes.
#include <doctest/doctest.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>

#include "ntraycer/accel/bvh_build.h"
#include "ntraycer/core/rng.h"
#include "test_util.h"

using namespace ntraycer;

namespace {

SceneDesc random_scene_desc(Rng& rng, int n, bool clustered) {
    SceneDesc d;
    d.materials.push_back({"m", "", Lambertian{}});
    auto rnd = [&] { return rng.next_float(); };
    for (int i = 0; i < n; ++i) {
        Vec3 c = clustered ? Vec3(0.5f) + 0.01f * Vec3(rnd(), rnd(), rnd())
                           : Vec3(rnd(), rnd(), rnd()) * 10.f;
        float s = 0.05f + rnd() * (clustered ? 0.5f : 1.5f);
        ObjectDesc o;
        int kind = int(rng.next_u32() % 3);
        if (kind == 0)
            o.shape = SphereShape{c, s * 0.5f};
        else if (kind == 1)
            o.shape = QuadShape{c, s * Vec3(rnd() - .5f, rnd() - .5f, rnd() - .5f),
                                s * Vec3(rnd() - .5f, rnd() - .5f, rnd() - .5f)};
        else
            o.shape = TriangleShape{c, c + s * Vec3(rnd(), rnd(), rnd() - .5f),
                                    c + s * Vec3(rnd() - .5f, rnd(), rnd())};
        d.objects.push_back(o);
    }
    return d;
}

/// n small triangles (edges about `size`) scattered in a 10-unit cube whose corner is at
/// `offset` on every axis.
SceneDesc triangle_soup_desc(Rng& rng, int n, float offset = 0.f, float size = 0.1f) {
    SceneDesc soup;
    soup.materials.push_back({"m", "", Lambertian{}});
    for (int i = 0; i < n; ++i) {
        const Vec3 c =
            Vec3(offset) + 10.f * Vec3(rng.next_float(), rng.next_float(), rng.next_float());
        ObjectDesc o;
        o.shape = TriangleShape{c, c + size * Vec3(rng.next_float(), 1.f, 0.f),
                                c + size * Vec3(0.f, rng.next_float(), 1.f)};
        soup.objects.push_back(o);
    }
    return soup;
}

RenderScene random_scene(Rng& rng, int n, bool clustered) {
    return RenderScene::build(random_scene_desc(rng, n, clustered));
}

/// How often (0, 1 or 2) the scene's closest-hit and any-hit queries for `ray` disagree with
/// brute force over every primitive; `hit` is set to whether the closest-hit query hit. With
/// same_prim false only the closest distance is compared, not which primitive (for rays that
/// meet several primitives at one point, a tie).
int brute_force_mismatches(const RenderScene& s, const Ray& ray, bool& hit, bool same_prim = true) {
    const ShearedRay sr(ray);
    Ray br = ray;
    Hit best;
    for (PrimRef p : s.prims) {
        Hit h;
        if (s.intersect_prim(p, sr, br, h)) {
            best = h;
            best.prim = p;
            br.tmax = h.t;
        }
    }
    Ray r = ray;
    Hit h;
    hit = s.intersect(r, h);
    int mismatches = 0;
    if (hit != best.prim.valid() ||
        (hit && (h.t != best.t || (same_prim && h.prim.bits != best.prim.bits))))
        ++mismatches;
    if (s.occluded(ray) != best.prim.valid()) ++mismatches;
    return mismatches;
}

}  // namespace

TEST_CASE("accel: BVH closest hit and any hit equal brute force on random scenes") {
    Rng rng(1234);
    for (int scene_i = 0; scene_i < 6; ++scene_i) {
        int n = scene_i < 2 ? 1 + scene_i * 5 : 2000 * scene_i;
        bool clustered = scene_i == 5;
        RenderScene s = random_scene(rng, n, clustered);
        CHECK(s.bvh.depth() < Bvh::kStackSize);
        int mismatches = 0, hits = 0;
        for (int i = 0; i < 3000; ++i) {
            Vec3 o = Vec3(rng.next_float(), rng.next_float(), rng.next_float()) * 14.f - Vec3(2.f);
            Vec3 target =
                clustered
                    ? Vec3(0.5f) + 0.3f * Vec3(rng.next_float(), rng.next_float(), rng.next_float())
                    : Vec3(rng.next_float(), rng.next_float(), rng.next_float()) * 10.f;
            Ray ray{o, target - o, 0.f, i % 4 == 0 ? 0.5f : kInfinity};
            bool hit;
            mismatches += brute_force_mismatches(s, ray, hit);
            hits += hit;
        }
        INFO("scene " << scene_i << " with " << n << " primitives, " << hits << " hits");
        CHECK(mismatches == 0);
        if (n > 100) CHECK(hits > 300);
    }
}

TEST_CASE(
    "accel: closest and any hit equal brute force far from the world origin (1e5 and 1e6 away)") {
    // A soup of triangles 10 units across, moved 1e5 and 1e6 from the origin, and rays from
    // inside it. Slab distances computed as plane / d - o / d lost the distance to cancellation
    // there (2 and 133 of these 10,000 rays missed their closest hit); (plane - o) / d does not.
    Rng rng(3);
    for (float offset : {1e5f, 1e6f}) {
        const RenderScene s = RenderScene::build(triangle_soup_desc(rng, 5000, offset, 0.4f));
        int mismatches = 0, hits = 0;
        for (int i = 0; i < 10000; ++i) {
            const Vec3 o =
                Vec3(offset) + 10.f * Vec3(rng.next_float(), rng.next_float(), rng.next_float());
            const Vec3 dir(rng.next_float() - 0.5f, rng.next_float() - 0.5f,
                           rng.next_float() - 0.5f);
            bool hit;
            mismatches += brute_force_mismatches(s, Ray{o, dir, 0.f, kInfinity}, hit);
            hits += hit;
        }
        INFO("offset " << offset << ": " << hits << " hits");
        CHECK(hits > 3000);
        CHECK(mismatches == 0);
    }
}

TEST_CASE(
    "accel: a ray with a zero direction component meets the boxes whose face planes hold its "
    "origin") {
    // Unit boxes on an integer grid (and flat ones, lo == hi on one axis), one per leaf, and
    // rays from grid points along directions with +0 or -0 components: the slab distance of a
    // plane through the origin is then 0 * inf = NaN. Each traversal must visit every box the
    // exact ray meets (before the fix, either sign of zero lost the boxes whose lo plane held
    // the origin). Denormal components, whose reciprocals overflow, behave as zeros.
    std::vector<Aabb> boxes;
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j)
            for (int k = 0; k < 4; ++k) {
                const Vec3 lo{float(i), float(j), float(k)};
                boxes.push_back(Aabb{lo, lo + Vec3(1.f)});
                if ((i + j + k) % 3 == 0)
                    boxes.push_back(Aabb{lo, lo + Vec3(i % 2 ? 0.f : 1.f, i % 2 ? 1.f : 0.f, 1.f)});
            }
    BvhBuildOptions opt;
    opt.max_leaf_size = 1;
    const Bvh bvh = Bvh::build(boxes, opt);
    // Exact (in double: every coordinate and direction here is a small dyadic number).
    auto meets = [](const Aabb& b, const Vec3& o, const Vec3& d) {
        double enter = 0.0, exit = std::numeric_limits<double>::infinity();
        for (int a = 0; a < 3; ++a) {
            if (d[a] == 0.f) {
                if (o[a] < b.lo[a] || o[a] > b.hi[a]) return false;
                continue;
            }
            double t0 = (double(b.lo[a]) - o[a]) / d[a], t1 = (double(b.hi[a]) - o[a]) / d[a];
            enter = std::max(enter, std::min(t0, t1));
            exit = std::min(exit, std::max(t0, t1));
        }
        return enter <= exit && enter <= double(std::numeric_limits<float>::max());
    };
    // 0x1p-140f: a denormal whose reciprocal overflows to infinity, as zero's does.
    const float coords[] = {-1.f, 0.f, 1.f, 2.f, 2.5f, 4.f, 5.f};
    const float comps[] = {0.f, -0.f, 1.f, -1.f, 0.5f, 0x1p-140f, -0x1p-140f};
    const bool avx2 = __builtin_cpu_supports("avx2");
    int missed_sse = 0, missed_avx2 = 0, met = 0, met_on_plane = 0;
    for (float ox : coords)
        for (float oy : coords)
            for (float oz : coords)
                for (float dx : comps)
                    for (float dy : comps)
                        for (float dz : comps) {
                            if (dx == 0.f && dy == 0.f && dz == 0.f) continue;
                            const Vec3 o(ox, oy, oz), d(dx, dy, dz);
                            std::vector<char> seen_sse(boxes.size(), 0), seen_avx2(boxes.size(), 0);
                            auto visit = [&](std::vector<char>& seen) {
                                return [&](uint32_t b, uint32_t e, Ray&) {
                                    for (uint32_t i = b; i < e; ++i) seen[bvh.order[i]] = 1;
                                    return false;
                                };
                            };
                            Ray ra{o, d, 0.f, kInfinity}, rb = ra;
                            bvh.traverse_sse<false>(ra, visit(seen_sse));
                            if (avx2) bvh.traverse_avx2<false>(rb, visit(seen_avx2));
                            for (size_t i = 0; i < boxes.size(); ++i) {
                                if (!meets(boxes[i], o, d)) continue;
                                ++met;
                                for (int a = 0; a < 3; ++a)
                                    if (std::fabs(d[a]) < 0x1p-126f &&
                                        (o[a] == boxes[i].lo[a] || o[a] == boxes[i].hi[a])) {
                                        ++met_on_plane;
                                        break;
                                    }
                                missed_sse += !seen_sse[i];
                                missed_avx2 += avx2 && !seen_avx2[i];
                            }
                        }
    INFO(met << " ray-box meetings, " << met_on_plane
             << " of them with the origin on a face plane of a zero component");
    CHECK(met_on_plane > 10000);
    CHECK(missed_sse == 0);
    CHECK(missed_avx2 == 0);
}

TEST_CASE(
    "accel: axis-parallel rays along the edges of grid quads, triangles and spheres equal brute "
    "force") {
    // The renderer's queries: unit quads, triangles and spheres in the cells of an integer grid,
    // and rays from grid points along the axes (the other components +0 or -0), so the origin lies
    // in face planes of many leaf boxes and the rays run along the primitives' edges.
    Rng rng(5);
    SceneDesc d;
    d.materials.push_back({"m", "", Lambertian{}});
    for (int i = 0; i < 3000; ++i) {
        const Vec3 c(float(rng.next_u32() % 8), float(rng.next_u32() % 8),
                     float(rng.next_u32() % 8));
        const int a = int(rng.next_u32() % 3);
        Vec3 u(0.f), v(0.f);
        u[(a + 1) % 3] = 1.f;
        v[(a + 2) % 3] = 1.f;
        ObjectDesc o;
        if (i % 3 == 0)
            o.shape = QuadShape{c, u, v};
        else if (i % 3 == 1)
            o.shape = TriangleShape{c, c + u, c + v};
        else  // its box's faces on the grid planes, touched by rays along the grid lines
            o.shape = SphereShape{c + Vec3(0.5f), 0.5f};
        d.objects.push_back(o);
    }
    const RenderScene s = RenderScene::build(d);
    int mismatches = 0, hits = 0;
    for (int i = 0; i < 20000; ++i) {
        Vec3 o(float(rng.next_u32() % 9), float(rng.next_u32() % 9), float(rng.next_u32() % 9));
        const int a = int(rng.next_u32() % 3);
        o[a] = rng.next_u32() % 2 ? -1.f : 9.f;
        Vec3 dir(rng.next_u32() % 2 ? 0.f : -0.f, rng.next_u32() % 2 ? 0.f : -0.f,
                 rng.next_u32() % 2 ? 0.f : -0.f);
        dir[a] = o[a] < 0.f ? 1.f : -1.f;
        // Half the rays move off the grid lines by half a unit on one other axis.
        if (i % 2) o[(a + 1) % 3] += 0.5f;
        // Rays along grid lines meet several primitives at one point (a tie), so the closest
        // distance is compared, not which primitive.
        bool hit;
        mismatches += brute_force_mismatches(s, Ray{o, dir, 0.f, kInfinity}, hit, false);
        hits += hit;
    }
    INFO(hits << " hits");
    CHECK(hits > 5000);
    CHECK(mismatches == 0);
}

TEST_CASE(
    "accel: a sphere's box holds the sphere exactly, and short rays find hits at its extreme "
    "points") {
    // The sphere test works in double on the exact centre +- radius; the box's c - r and c + r
    // in float round to nearest, up to half an ulp inside that, and must be rounded outward.
    Rng rng(21);
    SceneDesc d;
    d.materials.push_back({"m", "", Lambertian{}});
    std::vector<std::pair<Vec3, float>> inward;  // spheres whose c - r on x rounds up
    int outside = 0;
    for (int i = 0; i < 2000; ++i) {
        const float scale = std::pow(10.f, float(rng.next_u32() % 8) - 3.f);  // 1e-3 .. 1e4
        const Vec3 c = scale * Vec3(rng.next_float(), rng.next_float(), rng.next_float()) +
                       Vec3(30.f * float(i), 0.f, 0.f);
        const float r = 0.001f + scale * 0.5f * rng.next_float();
        const Sphere sp{c, r};
        const Aabb b = sp.bounds();
        for (int a = 0; a < 3; ++a) {
            // Exact in double: c and r are floats within 2^29 of each other's magnitude.
            outside += double(b.lo[a]) > double(c[a]) - double(r);
            outside += double(b.hi[a]) < double(c[a]) + double(r);
        }
        if (double(c.x - r) > double(c.x) - double(r) && inward.size() < 200)
            inward.push_back({c, r});
    }
    CHECK(outside == 0);
    REQUIRE(inward.size() >= 50);
    // A scene of those spheres, far apart; rays along +x aimed at each one's extreme point,
    // ending just past the hit, before the float c - r: a box rounded inward is missed.
    for (size_t i = 0; i < inward.size(); ++i) {
        ObjectDesc o;
        o.shape = SphereShape{inward[i].first + Vec3(0.f, 0.f, 1e5f * float(i)), inward[i].second};
        d.objects.push_back(o);
    }
    const RenderScene s = RenderScene::build(d);
    int missed = 0;
    for (size_t i = 0; i < inward.size(); ++i) {
        const Vec3 c = inward[i].first + Vec3(0.f, 0.f, 1e5f * float(i));
        const float r = inward[i].second;
        const Vec3 o(c.x - r - 4.f * r, c.y, c.z);
        Ray ray{o, Vec3(1.f, 0.f, 0.f), 0.f, kInfinity};
        Hit h;
        REQUIRE(Sphere{c, r}.intersect(ray, h));
        ray.tmax = next_float_up(h.t);
        Ray rc = ray;
        Hit hc;
        missed += !s.intersect(rc, hc);
        missed += !s.occluded(ray);
    }
    INFO(inward.size() << " spheres whose float c - r lies inside the sphere");
    CHECK(missed == 0);
}

TEST_CASE("accel: triangles sit in blocks of four, each leaf's runs in the fewest group tests") {
    // Where each run of triangles starts: a run of one never pads, a run that fits the rest of
    // the block stays, one that would take an extra group test moves to the next block.
    CHECK(triangle_run_start(3, 1) == 3);
    CHECK(triangle_run_start(1, 3) == 1);
    CHECK(triangle_run_start(2, 3) == 4);
    CHECK(triangle_run_start(1, 4) == 4);
    CHECK(triangle_run_start(3, 5) == 3);  // 1 + 4: two tests either way
    CHECK(triangle_run_start(3, 6) == 4);
    CHECK(triangle_run_start(8, 8) == 8);
    Rng rng(31);
    // A mixed scene (triangles beside quads and spheres in leaves; one node visit costs one
    // primitive) and a triangle soup of 70,000 (from 65,536 primitives leaves are costed in
    // groups of four).
    for (int n : {6000, 70000}) {
        SceneDesc d = n == 6000 ? random_scene_desc(rng, n, false) : triangle_soup_desc(rng, n);
        RenderScene s = RenderScene::build(d);
        INFO(n << " primitives, " << s.triangle_count << " triangles, " << s.tri_blocks.size()
               << " blocks");
        // Every triangle slot named once; the runs of each leaf (consecutive triangles) take
        // ceil(length / 4) blocks each; leaves of triangles only are marked as such.
        std::vector<int> named(s.tri_blocks.size() * 4, 0);
        size_t tests = 0, fewest = 0, triangle_leaves = 0, leaves = 0;
        for (const auto& node : s.bvh.wide)
            for (int c = 0; c < kBvhWidth; ++c) {
                if (node.count[c] == 0 || node.count[c] == BvhWideNode::kEmpty) continue;
                ++leaves;
                const uint32_t b = node.child[c], e = b + node.count[c];
                std::vector<PrimRef> in_leaf;
                s.for_each_leaf_prim(b, e, [&](PrimRef p) { in_leaf.push_back(p); });
                const bool all_triangles =
                    std::all_of(in_leaf.begin(), in_leaf.end(),
                                [](PrimRef p) { return p.kind() == PrimKind::Triangle; });
                CHECK(bool(b & RenderScene::kTriangleLeaf) == all_triangles);
                triangle_leaves += all_triangles;
                for (size_t i = 0; i < in_leaf.size();) {
                    if (in_leaf[i].kind() != PrimKind::Triangle) {
                        ++i;
                        continue;
                    }
                    size_t run = 0;
                    while (i + run < in_leaf.size() &&
                           in_leaf[i + run].kind() == PrimKind::Triangle)
                        ++run;
                    const uint32_t s0 = in_leaf[i].index(), s_last = in_leaf[i + run - 1].index();
                    for (size_t k = i; k < i + run; ++k) {
                        CHECK(in_leaf[k].index() == s0 + (k - i));  // consecutive slots
                        named[in_leaf[k].index()]++;
                    }
                    fewest += (run + 3) / 4;
                    tests += (s_last >> 2) - (s0 >> 2) + 1;  // blocks the run spans
                    i += run;
                }
            }
        CHECK(triangle_leaves > 0);
        if (n == 70000) CHECK(triangle_leaves == leaves);
        CHECK(tests == fewest);
        size_t once = 0;
        for (int c : named) {
            CHECK(c <= 1);
            once += size_t(c == 1);
        }
        CHECK(once == s.triangle_count);
        CHECK(s.tri_blocks.size() * 4 < 2 * s.triangle_count + 4);
        // The named slots hold the description's triangles, each once (identity transforms
        // leave the vertices exact).
        using Key = std::array<float, 9>;
        auto key = [](const Vec3& a, const Vec3& b, const Vec3& c) {
            return Key{a.x, a.y, a.z, b.x, b.y, b.z, c.x, c.y, c.z};
        };
        std::vector<Key> want, got;
        for (const ObjectDesc& o : d.objects)
            if (auto* t = std::get_if<TriangleShape>(&o.shape))
                want.push_back(key(t->p0, t->p1, t->p2));
        for (uint32_t slot = 0; slot < named.size(); ++slot)
            if (named[slot]) {
                const Triangle t = s.triangle(slot);
                got.push_back(key(t.p0, t.p1, t.p2));
            }
        std::sort(want.begin(), want.end());
        std::sort(got.begin(), got.end());
        CHECK(want == got);
        // Closest and any hit through both kinds of leaf equal brute force over every primitive.
        int mismatches = 0, hits = 0;
        for (int i = 0; i < 150; ++i) {
            const Vec3 o =
                Vec3(rng.next_float(), rng.next_float(), rng.next_float()) * 14.f - Vec3(2.f);
            const Vec3 target = Vec3(rng.next_float(), rng.next_float(), rng.next_float()) * 10.f;
            bool hit;
            mismatches += brute_force_mismatches(s, Ray{o, target - o, 0.f, kInfinity}, hit);
            hits += hit;
        }
        CHECK(mismatches == 0);
        CHECK(hits > 30);
    }
}

TEST_CASE("accel: empty input and all-identical boxes build valid trees") {
    Bvh empty = Bvh::build({});
    Ray r{Vec3(0.f), Vec3(1.f, 0.f, 0.f)};
    CHECK_FALSE(empty.traverse<false>(r, [](uint32_t, uint32_t, Ray&) { return true; }));
    std::vector<Aabb> same(1000, Aabb{Vec3(0.f), Vec3(1.f)});
    Bvh b = Bvh::build(same);
    // Every primitive must be reachable exactly once through the wide tree.
    std::vector<int> seen(same.size(), 0);
    for (const auto& n : b.wide)
        for (int c = 0; c < kBvhWidth; ++c)
            if (n.count[c] != BvhWideNode::kEmpty && n.count[c] > 0)
                for (uint32_t i = n.child[c]; i < n.child[c] + n.count[c]; ++i) seen[b.order[i]]++;
    for (int c : seen) CHECK(c == 1);
    CHECK((kBvhWidth - 1) * b.depth() + 1 < Bvh::kStackSize);
}

TEST_CASE("accel: the AVX2 traversal returns the SSE traversal's hits, bit for bit") {
    if (!__builtin_cpu_supports("avx2")) {
        MESSAGE("this CPU has no AVX2: only the SSE traversal exists here");
        return;
    }
    Rng rng(99);
    RenderScene s = random_scene(rng, 6000, false);
    int compared = 0, hits = 0, mismatches = 0;
    for (int i = 0; i < 20000; ++i) {
        Vec3 o = Vec3(rng.next_float(), rng.next_float(), rng.next_float()) * 14.f - Vec3(2.f);
        Vec3 target = Vec3(rng.next_float(), rng.next_float(), rng.next_float()) * 10.f;
        const Ray ray{o, target - o, 0.f, i % 4 == 0 ? 0.5f : kInfinity};
        const ShearedRay sr(ray);
        Hit ha, hb;
        auto leaf = [&](Hit& best) {
            return [&](uint32_t b, uint32_t e, Ray& r) {
                bool any = false;
                s.for_each_leaf_prim(b, e, [&](PrimRef p) {
                    Hit h;
                    if (s.intersect_prim(p, sr, r, h)) {
                        best = h;
                        best.prim = p;
                        r.tmax = h.t;
                        any = true;
                    }
                });
                return any;
            };
        };
        Ray ra = ray, rb = ray;
        const bool a = s.bvh.traverse_sse<false>(ra, leaf(ha));
        const bool b = s.bvh.traverse_avx2<false>(rb, leaf(hb));
        ++compared;
        hits += a;
        if (a != b || (a && (ha.t != hb.t || ha.u != hb.u || ha.prim.bits != hb.prim.bits)))
            ++mismatches;
        Ray oa = ray, ob = ray;
        Hit ia, ib;
        if (s.bvh.traverse_sse<true>(oa, leaf(ia)) != s.bvh.traverse_avx2<true>(ob, leaf(ib)))
            ++mismatches;
    }
    INFO(compared << " rays, " << hits << " hits");
    CHECK(hits > 1000);
    CHECK(mismatches == 0);
}

TEST_CASE(
    "accel: the renderer's queries return the same hits with the SSE and the AVX2 traversal") {
    if (!__builtin_cpu_supports("avx2")) {
        MESSAGE("this CPU has no AVX2: only the SSE traversal exists here");
        return;
    }
    // The renderer's own leaf callbacks (the AVX2 traversal tests runs that reach into a second
    // block eight-wide): a mixed scene, and a soup of 70,000 triangles whose leaves of five to
    // eight take two blocks.
    Rng rng(17);
    for (int n : {6000, 70000}) {
        const RenderScene s = RenderScene::build(n == 6000 ? random_scene_desc(rng, n, false)
                                                           : triangle_soup_desc(rng, n));
        size_t two_block_leaves = 0;
        for (const BvhLeafRef& l : s.bvh.leaves())
            if (s.bvh.wide[l.node].child[l.c] & RenderScene::kTriangleLeaf) {
                const uint32_t s0 = s.bvh.wide[l.node].child[l.c] & ~RenderScene::kTriangleLeaf;
                two_block_leaves += (s0 >> 2) != ((s0 + l.count - 1) >> 2);
            }
        INFO(n << " primitives, " << two_block_leaves << " leaves over two blocks");
        if (n == 70000) CHECK(two_block_leaves > 1000);
        int hits = 0, mismatches = 0;
        for (int i = 0; i < 20000; ++i) {
            const Vec3 o =
                Vec3(rng.next_float(), rng.next_float(), rng.next_float()) * 14.f - Vec3(2.f);
            const Vec3 target = Vec3(rng.next_float(), rng.next_float(), rng.next_float()) * 10.f;
            const Ray ray{o, target - o, 0.f, i % 4 == 0 ? 5.f : kInfinity};
            const ShearedRay sr(ray);
            Hit ha, hb;
            Ray ra = ray, rb = ray;
            const bool a = s.bvh.traverse_sse<false>(ra, s.closest_leaf(sr, ha));
            const bool b = s.bvh.traverse_avx2<false>(rb, s.closest_leaf(sr, hb));
            hits += a;
            if (a != b || (a && (ha.t != hb.t || ha.u != hb.u || ha.v != hb.v ||
                                 ha.prim.bits != hb.prim.bits)))
                ++mismatches;
            Ray oa = ray, ob = ray;
            if (s.bvh.traverse_sse<true>(oa, s.occluded_leaf(sr)) !=
                s.bvh.traverse_avx2<true>(ob, s.occluded_leaf(sr)))
                ++mismatches;
            Ray oc = ray;
            if (s.bvh.traverse_sse<true>(oc, s.occluded_leaf(sr)) != a) ++mismatches;
        }
        CHECK(hits > 2000);
        CHECK(mismatches == 0);
    }
}

namespace {

/// Unnormalised half area, as the collapse computes it.
double half_area_of(const Vec3& lo, const Vec3& hi) {
    const Vec3 e = hi - lo;
    return double(e.x * e.y + e.y * e.z + e.z * e.x);
}

/// SAH cost of a wide tree (a node visit costs c_node, a leaf its blocks, each times its box's
/// half area); the root's box is the union of its children's.
double wide_cost(const Bvh& b, const BvhBuildOptions& opt, uint32_t i, const Vec3& lo,
                 const Vec3& hi, size_t& leaf_prims, uint32_t& largest_leaf) {
    const BvhWideNode& n = b.wide[i];
    double cost = opt.traversal_cost * half_area_of(lo, hi);
    for (int c = 0; c < kBvhWidth; ++c) {
        if (n.count[c] == BvhWideNode::kEmpty) continue;
        const Vec3 clo(n.lo_x[c], n.lo_y[c], n.lo_z[c]), chi(n.hi_x[c], n.hi_y[c], n.hi_z[c]);
        if (n.count[c] > 0) {
            cost += half_area_of(clo, chi) * double(opt.leaf_cost(n.count[c]));
            leaf_prims += n.count[c];
            largest_leaf = std::max(largest_leaf, n.count[c]);
        } else {
            cost += wide_cost(b, opt, n.child[c], clo, chi, leaf_prims, largest_leaf);
        }
    }
    return cost;
}

/// The cheapest collapse of the binary tree, by enumerating every set of at most eight nodes
/// that can fill a wide node's slots (independent of the dynamic programme it checks).
struct BruteCollapse {
    const std::vector<BvhNode>& bin;
    const BvhBuildOptions& opt;
    std::vector<uint32_t> prims;

    uint32_t count_prims(uint32_t n) {
        return prims[n] = bin[n].count > 0
                              ? bin[n].count
                              : count_prims(bin[n].first) + count_prims(bin[n].first + 1);
    }
    double area(uint32_t n) const { return half_area_of(bin[n].lo, bin[n].hi); }
    /// Every set of at most eight nodes that covers n's subtree exactly: {n} or a set of its
    /// left child's joined with one of its right child's.
    std::vector<std::vector<uint32_t>> covers(uint32_t n) const {
        std::vector<std::vector<uint32_t>> out{{n}};
        if (bin[n].count > 0) return out;
        const auto l = covers(bin[n].first), r = covers(bin[n].first + 1);
        for (const auto& a : l)
            for (const auto& b : r)
                if (a.size() + b.size() <= size_t(kBvhWidth)) {
                    out.push_back(a);
                    out.back().insert(out.back().end(), b.begin(), b.end());
                }
        return out;
    }
    /// Cheapest cost of node n filling one slot: a binary leaf stays a leaf, an inner node
    /// becomes a wide node; or, where its primitives fit one leaf, a leaf (after the builder's
    /// SAH leaves that never pays, this checks it; with collapse_leaves the collapse does it).
    double slot(uint32_t n) const {
        double best = std::numeric_limits<double>::infinity();
        if (prims[n] <= opt.max_leaf_size) best = area(n) * double(opt.leaf_cost(prims[n]));
        if (bin[n].count == 0) best = std::min(best, wide(n));
        return best;
    }
    /// Cheapest cost of inner node n as a wide node.
    double wide(uint32_t n) const {
        double best = std::numeric_limits<double>::infinity();
        for (const auto& a : covers(bin[n].first))
            for (const auto& b : covers(bin[n].first + 1)) {
                if (a.size() + b.size() > size_t(kBvhWidth)) continue;
                double c = 0.0;
                for (uint32_t s : a) c += slot(s);
                for (uint32_t s : b) c += slot(s);
                best = std::min(best, c);
            }
        return opt.traversal_cost * area(n) + best;
    }
};

}  // namespace

TEST_CASE("accel: the wide tree is the cheapest collapse of the binary tree (brute force)") {
    // Small random scenes, so that every collapse can be enumerated; leaf sizes, costing and
    // node cost varied, and the leaves chosen by the builder or (collapse_leaves, the second
    // half) by the collapse from a binary tree split down to single primitives. (Fails when the
    // slots are divided evenly instead of optimally, or without the collapse's leaf option.)
    Rng rng(2017);
    for (int trial = 0; trial < 48; ++trial) {
        const int n = 10 + trial % 24;
        std::vector<Aabb> boxes;
        for (int i = 0; i < n; ++i) {
            const Vec3 c(rng.next_float() * 10.f, rng.next_float() * 10.f, rng.next_float() * 10.f);
            const Vec3 h = Vec3(rng.next_float(), rng.next_float(), rng.next_float()) *
                           (0.1f + 2.f * rng.next_float());
            boxes.push_back(Aabb{c - h, c + h});
        }
        BvhBuildOptions opt;
        opt.keep_binary = true;
        opt.max_leaf_size = trial % 3 == 0 ? 8 : 3;
        opt.cost_block = trial % 2 == 0 ? (trial % 4 == 0 ? 8 : 4) : 1;
        opt.traversal_cost = trial % 4 == 1 ? 0.3f : 1.f;
        opt.collapse_leaves = trial >= 24;
        const Bvh b = Bvh::build(boxes, opt);
        REQUIRE(b.nodes.size() > 1);
        if (opt.collapse_leaves)  // the binary tree goes down to single primitives
            for (const BvhNode& bn : b.nodes) CHECK(bn.count <= 1);
        BruteCollapse brute{b.nodes, opt, std::vector<uint32_t>(b.nodes.size())};
        brute.count_prims(0);
        const double best = brute.wide(0);
        size_t leaf_prims = 0;
        uint32_t largest = 0;
        const double got = wide_cost(b, opt, 0, b.nodes[0].lo, b.nodes[0].hi, leaf_prims, largest);
        INFO("trial " << trial << ": " << n << " boxes, " << b.nodes.size() << " binary nodes");
        CHECK(got == doctest::Approx(best).epsilon(1e-5));
        CHECK(leaf_prims == size_t(n));  // every primitive in exactly one leaf (counts add up)
        CHECK(largest <= opt.max_leaf_size);
    }
}

TEST_CASE("accel: with collapse_leaves the Cornell box's walls get leaves of their own") {
    // scenes/cornell.json's nine boxes: five walls and the light (flat), two spheres, a triangle
    // on the floor. The binary SAH put the two side walls and the back wall in one leaf, whose
    // box is the whole room (every ray inside tests all three), as splitting it would cost a
    // binary node visit; the collapse puts them in the root's free slots, at a lower SAH cost.
    const std::vector<Aabb> boxes = {
        {Vec3(555, 0, 0), Vec3(555, 555, 555)},      {Vec3(0, 0, 0), Vec3(0, 555, 555)},
        {Vec3(213, 554, 227), Vec3(343, 554, 332)},  {Vec3(0, 0, 0), Vec3(555, 0, 555)},
        {Vec3(0, 555, 0), Vec3(555, 555, 555)},      {Vec3(0, 0, 555), Vec3(555, 555, 555)},
        {Vec3(100, 0, 100), Vec3(280, 180, 280)},    {Vec3(310, 0, 280), Vec3(490, 180, 460)},
        {Vec3(300, 0.5f, 100), Vec3(450, 0.5f, 220)}};
    auto cost_and_room_leaves = [&](bool collapse, int& room_leaves) {
        BvhBuildOptions opt = BvhBuildOptions::for_primitives(boxes.size());
        opt.collapse_leaves = collapse;
        const Bvh b = Bvh::build(boxes, opt);
        room_leaves = 0;
        for (const BvhLeafRef& l : b.leaves()) {
            const BvhWideNode& w = b.wide[l.node];
            const Vec3 lo(w.lo_x[l.c], w.lo_y[l.c], w.lo_z[l.c]),
                hi(w.hi_x[l.c], w.hi_y[l.c], w.hi_z[l.c]);
            room_leaves += l.count > 1 && glm::all(glm::equal(hi - lo, Vec3(555.f)));
        }
        size_t prims = 0;
        uint32_t largest = 0;
        return wide_cost(b, opt, 0, Vec3(0.f), Vec3(555.f), prims, largest);
    };
    int room_before = 0, room_after = 0;
    const double before = cost_and_room_leaves(false, room_before);
    const double after = cost_and_room_leaves(true, room_after);
    INFO("SAH cost " << before << " -> " << after);
    CHECK(room_before == 1);
    CHECK(room_after == 0);
    CHECK(after < 0.8 * before);
}

TEST_CASE("accel: leaf groups by scene size, and the NTRAYCER_BVH_LEAF_GROUP override") {
    const char* before = std::getenv("NTRAYCER_BVH_LEAF_GROUP");
    const std::string saved = before ? before : "";
    ::unsetenv("NTRAYCER_BVH_LEAF_GROUP");
    CHECK(BvhBuildOptions::for_primitives(65535).cost_block == 1);
    CHECK(BvhBuildOptions::for_primitives(65536).cost_block == 8);
    ::setenv("NTRAYCER_BVH_LEAF_GROUP", "4", 1);
    CHECK(BvhBuildOptions::for_primitives(100).cost_block == 4);
    CHECK(BvhBuildOptions::for_primitives(1000000).cost_block == 4);
    for (const char* bad : {"0", "65", "-1", "8x", "", "eight"}) {  // ignored: the default stands
        ::setenv("NTRAYCER_BVH_LEAF_GROUP", bad, 1);
        CHECK(BvhBuildOptions::for_primitives(100).cost_block == 1);
        CHECK(BvhBuildOptions::for_primitives(1000000).cost_block == 8);
    }
    if (before)
        ::setenv("NTRAYCER_BVH_LEAF_GROUP", saved.c_str(), 1);
    else
        ::unsetenv("NTRAYCER_BVH_LEAF_GROUP");
}

TEST_CASE("accel: the tree is the same, byte for byte, on one thread and on several") {
    // The build and the collapse run as parallel tasks; where each wide node lands must not
    // depend on which task runs first (renders must not depend on the thread count).
    Rng rng(4242);
    std::vector<Aabb> boxes;
    for (int i = 0; i < 100000; ++i) {  // above 65,536: the large-scene costing
        const Vec3 c(rng.next_float() * 100.f, rng.next_float() * 100.f, rng.next_float() * 10.f);
        const Vec3 h = Vec3(rng.next_float(), rng.next_float(), rng.next_float()) * 0.3f;
        boxes.push_back(Aabb{c - h, c + h});
    }
    const BvhBuildOptions opt = BvhBuildOptions::for_primitives(boxes.size());
    Bvh one, many;
    tbb::task_arena(1).execute([&] { one = Bvh::build(boxes, opt); });
    tbb::task_arena(2).execute([&] { many = Bvh::build(boxes, opt); });
    REQUIRE(one.wide.size() == many.wide.size());
    CHECK(one.wide.size() > 1000);
    CHECK(std::memcmp(one.wide.data(), many.wide.data(), one.wide.size() * sizeof(BvhWideNode)) ==
          0);
    CHECK(one.order == many.order);
    // Nodes binned in parallel (by default only those of 65,536 primitives or more; here every
    // node of 64 or more) get the same bins, so the same tree, whatever the chunks.
    BvhBuildOptions chunked = opt;
    chunked.parallel_binning = 64;
    Bvh c1, c2;
    tbb::task_arena(1).execute([&] { c1 = Bvh::build(boxes, chunked); });
    tbb::task_arena(2).execute([&] { c2 = Bvh::build(boxes, chunked); });
    for (const Bvh* c : {&c1, &c2}) {
        REQUIRE(c->wide.size() == one.wide.size());
        CHECK(std::memcmp(one.wide.data(), c->wide.data(), one.wide.size() * sizeof(BvhWideNode)) ==
              0);
        CHECK(one.order == c->order);
    }
}

namespace {

/// The binned-SAH build written plainly, one pass per step and without the builder's shortcuts
/// (no leaf decision before binning, every split position of every axis swept, scalar bins,
/// std::partition): the specification that Bvh::build's binary tree must match node for node.
struct ReferenceBuilder {
    static constexpr int kBins = 32;
    const std::vector<Aabb>& boxes;
    const BvhBuildOptions& opt;
    std::vector<uint32_t> order;

    struct Node {
        Aabb box;
        uint32_t begin = 0, end = 0;  // leaf range in order
        int left = -1, right = -1;    // children (inner nodes)
    };
    std::vector<Node> nodes;

    static int bin_index(float f) {
        return f >= float(kBins - 1) ? kBins - 1 : f > 0.f ? int(f) : 0;
    }

    int build(uint32_t begin, uint32_t end, int depth) {
        Aabb box, cb;
        for (uint32_t i = begin; i < end; ++i) {
            box.extend(boxes[order[i]]);
            cb.extend(boxes[order[i]].center());
        }
        const int id = int(nodes.size());
        nodes.push_back({box, begin, end});
        const uint32_t n = end - begin;
        if (n == 1) return id;
        const Vec3 clo = cb.lo, ext = cb.hi - cb.lo;
        uint32_t mid = begin;
        bool split_found = false;
        if (depth < Bvh::kMaxSahDepth && std::max(ext.x, std::max(ext.y, ext.z)) > 0.f) {
            float scale[3];
            bool ok[3];
            for (int a = 0; a < 3; ++a) {
                scale[a] = float(kBins) / ext[a];
                ok[a] = ext[a] > 0.f && std::isfinite(scale[a]);
                if (!ok[a]) scale[a] = 0.f;
            }
            auto bin = [&](uint32_t prim, int a) {
                return bin_index((boxes[prim].center()[a] - clo[a]) * scale[a]);
            };
            float best = kInfinity;
            int best_axis = -1, best_bin = -1;
            for (int a = 0; a < 3; ++a) {
                if (!ok[a]) continue;
                Aabb bb[kBins];
                uint32_t cnt[kBins] = {};
                for (uint32_t i = begin; i < end; ++i) {
                    bb[bin(order[i], a)].extend(boxes[order[i]]);
                    cnt[bin(order[i], a)]++;
                }
                for (int b = 0; b + 1 < kBins; ++b) {  // split after bin b
                    Aabb l, r;
                    uint32_t nl = 0, nr = 0;
                    for (int k = 0; k <= b; ++k) l.extend(bb[k]), nl += cnt[k];
                    for (int k = kBins - 1; k > b; --k) r.extend(bb[k]), nr += cnt[k];
                    if (nl == 0 || nr == 0) continue;
                    const float c =
                        l.half_area() * opt.leaf_cost(nl) + r.half_area() * opt.leaf_cost(nr);
                    if (c < best) best = c, best_axis = a, best_bin = b;
                }
            }
            if (best_axis >= 0) {
                const float pa = box.half_area();
                const float split_cost =
                    opt.traversal_cost + (pa > 0.f ? best / pa : opt.leaf_cost(n));
                if (!opt.collapse_leaves && n <= opt.max_leaf_size &&
                    opt.leaf_cost(n) <= split_cost)
                    return id;
                mid = uint32_t(
                    std::partition(order.begin() + begin, order.begin() + end,
                                   [&](uint32_t p) { return bin(p, best_axis) <= best_bin; }) -
                    order.begin());
                split_found = mid > begin && mid < end;
            }
        }
        if (!split_found) {
            if (n <= opt.max_leaf_size) return id;
            const int axis = Aabb{clo, clo + ext}.largest_axis();
            mid = begin + n / 2;
            std::nth_element(order.begin() + begin, order.begin() + mid, order.begin() + end,
                             [&](uint32_t a, uint32_t b) {
                                 return boxes[a].center()[axis] < boxes[b].center()[axis];
                             });
        }
        const int l = build(begin, mid, depth + 1);
        const int r = build(mid, end, depth + 1);
        nodes[size_t(id)].left = l;
        nodes[size_t(id)].right = r;
        return id;
    }
};

/// Number of nodes where Bvh's binary node bn and the reference's node rn differ (box compared
/// as floats, so -0 == +0: the builder may meet a zero plane's two signs in another order).
int tree_differences(const Bvh& bvh, uint32_t bn, const ReferenceBuilder& ref, int rn) {
    const BvhNode& b = bvh.nodes[bn];
    const ReferenceBuilder::Node& r = ref.nodes[size_t(rn)];
    const bool same_box = b.lo == r.box.lo && b.hi == r.box.hi;
    const bool ref_leaf = r.left < 0;
    if ((b.count > 0) != ref_leaf || !same_box) return 1;
    if (ref_leaf) return b.first == r.begin && b.first + b.count == r.end ? 0 : 1;
    return tree_differences(bvh, b.first, ref, r.left) +
           tree_differences(bvh, b.first + 1, ref, r.right);
}

}  // namespace

TEST_CASE("accel: the builder's binary tree is the plain binned-SAH reference's, node for node") {
    // Guards the builder's shortcuts (a node whose leaf costs no more than a node visit is made
    // a leaf without binning, only non-empty bins swept, branch-free binning, SIMD classification
    // with std::partition's order): any change of a split, a leaf or the leaf order fails here.
    // Fails, for example, when the leaf shortcut tests leaf_cost(n) < 2 * traversal_cost.
    Rng rng(99);
    struct Case {
        int n;
        // 0 random, 1 flat (z = 0), 2 all centroids on a line, 3 all identical, 4 few distinct,
        // 5 in order along a curve, as a mesh's triangles come (long runs of one side in the
        // partition: its branch on the side is taken there, masked elsewhere)
        int shape;
    };
    const Case cases[] = {{2, 0},   {5, 0},    {9, 0},     {40, 0},   {64, 0},
                          {65, 0},  {300, 0},  {5000, 0},  {3000, 1}, {200, 2},
                          {100, 3}, {1000, 4}, {20000, 0}, {5000, 5}, {20000, 5}};
    int trial = 0;
    for (const Case& c : cases)
        for (int variant = 0; variant < 6; ++variant, ++trial) {
            std::vector<Aabb> boxes;
            for (int i = 0; i < c.n; ++i) {
                Vec3 p(rng.next_float() * 20.f - 10.f, rng.next_float() * 20.f - 10.f,
                       rng.next_float() * 4.f - 2.f);
                if (c.shape == 1) p.z = 0.f;
                if (c.shape == 2) p = Vec3(p.x, 0.f, 0.f);
                if (c.shape == 3) p = Vec3(1.f, 2.f, 3.f);
                if (c.shape == 4)
                    p = Vec3(float(rng.next_u32() % 3), 0.f, float(rng.next_u32() % 2));
                if (c.shape == 5) {
                    const float u = float(i) / float(c.n);
                    p = Vec3(20.f * u - 10.f, 8.f * std::sin(40.f * u), 0.2f * p.z);
                }
                const Vec3 h = Vec3(rng.next_float(), rng.next_float(),
                                    c.shape == 1 ? 0.f : rng.next_float()) *
                               (0.01f + rng.next_float());
                boxes.push_back(Aabb{p - h, p + h});
            }
            BvhBuildOptions opt = BvhBuildOptions::for_primitives(boxes.size());
            opt.keep_binary = true;
            if (variant == 1) opt.cost_block = opt.cost_block == 1 ? 8 : 1;
            if (variant == 2) opt.max_leaf_size = 3;
            if (variant == 3) opt.traversal_cost = 0.3f;
            if (variant == 4) opt.collapse_leaves = true;
            if (variant == 5)
                opt.parallel_binning = 64;  // every node of 64 or more binned in chunks of 64
            Bvh bvh;
            tbb::task_arena(2).execute([&] { bvh = Bvh::build(boxes, opt); });
            ReferenceBuilder ref{boxes, opt, {}, {}};
            for (uint32_t i = 0; i < uint32_t(c.n); ++i) ref.order.push_back(i);
            ref.build(0, uint32_t(c.n), 1);
            INFO("trial " << trial << ": " << c.n << " boxes, shape " << c.shape << ", variant "
                          << variant);
            REQUIRE(bvh.nodes.size() == ref.nodes.size());
            CHECK(tree_differences(bvh, 0, ref, 0) == 0);
            CHECK(bvh.order == ref.order);
        }
}

namespace {

/// n random boxes for the builder's stages: small boxes scattered in a 10-unit cube, some
/// sharing a centroid coordinate (equal bins), some degenerate (points).
std::vector<bvh_build::BuildBox> stage_boxes(Rng& rng, int n) {
    std::vector<bvh_build::BuildBox> pb(static_cast<size_t>(n));
    for (int i = 0; i < n; ++i) {
        Vec3 c = 10.f * Vec3(rng.next_float(), rng.next_float(), rng.next_float());
        if (i % 7 == 0) c.y = 3.f;
        const Vec3 e = (i % 11 == 0)
                           ? Vec3(0.f)
                           : 0.3f * Vec3(rng.next_float(), rng.next_float(), rng.next_float());
        pb[size_t(i)].lo = _mm_setr_ps(c.x - e.x, c.y - e.y, c.z - e.z, 0.f);
        pb[size_t(i)].hi = _mm_setr_ps(c.x + e.x, c.y + e.y, c.z + e.z, 0.f);
    }
    return pb;
}

Vec3 centroid3(const bvh_build::BuildBox& b) { return bvh_build::to_vec3(bvh_build::centroid(b)); }

}  // namespace

TEST_CASE("bvh build stages: binning, split search and partition against plain references") {
    using namespace bvh_build;
    Rng rng(99);
    for (int trial = 0; trial < 40; ++trial) {
        const int n = 2 + int(rng.next_u32() % 3000);
        const std::vector<BuildBox> pb = stage_boxes(rng, n);
        std::vector<uint32_t> ord(static_cast<size_t>(n));
        for (int i = 0; i < n; ++i) ord[size_t(i)] = uint32_t(i);
        Bounds all;
        for (const BuildBox& b : pb) all.add(b, centroid(b));
        const Vec3 clo = to_vec3(all.clo), ext = to_vec3(all.chi) - clo;
        const BinFrame f = BinFrame::of(clo, ext);

        // Binning: every primitive in one bin per axis, the bin's box holding it; binning in two
        // halves and merging gives the same bins, bit for bit.
        Bins bins = Bins::empty();
        bins.add(pb.data(), ord.data(), 0, uint32_t(n), f);
        Bins halves = Bins::empty(), second = Bins::empty();
        halves.add(pb.data(), ord.data(), 0, uint32_t(n / 2), f);
        second.add(pb.data(), ord.data(), uint32_t(n / 2), uint32_t(n), f);
        halves.merge(second);
        CHECK(std::memcmp(&halves, &bins, sizeof(Bins)) == 0);
        for (int a = 0; a < 3; ++a) {
            uint32_t total = 0;
            for (int b = 0; b < kBins; ++b) total += bins.count[a * kBins + b];
            CHECK(total == uint32_t(n));
        }
        int outside = 0;
        for (int i = 0; i < n; ++i) {
            alignas(16) int k[4];
            _mm_store_si128(reinterpret_cast<__m128i*>(k), bin_of(centroid(pb[size_t(i)]), f));
            for (int a = 0; a < 3; ++a) {
                const BuildBox& bb = bins.box[a * kBins + k[a]];
                const Vec3 lo = to_vec3(bb.lo), hi = to_vec3(bb.hi);
                const Vec3 plo = to_vec3(pb[size_t(i)].lo), phi = to_vec3(pb[size_t(i)].hi);
                outside += !(lo.x <= plo.x && lo.y <= plo.y && lo.z <= plo.z && hi.x >= phi.x &&
                             hi.y >= phi.y && hi.z >= phi.z);
            }
        }
        CHECK(outside == 0);

        // Split search: the brute-force minimum over every boundary between bins on every ok
        // axis (empty bins included), costed from the primitives themselves.
        const LeafCost cost(trial % 2 ? 8 : 1);
        const Split s = find_split(bins, f, cost);
        float best = kInfinity;
        for (int a = 0; a < 3; ++a) {
            if (!f.axis_ok[a]) continue;
            for (int b = 0; b + 1 < kBins; ++b) {
                Aabb l, r;
                uint32_t nl = 0, nr = 0;
                for (int i = 0; i < n; ++i) {
                    alignas(16) int k[4];
                    _mm_store_si128(reinterpret_cast<__m128i*>(k),
                                    bin_of(centroid(pb[size_t(i)]), f));
                    const Aabb box{to_vec3(pb[size_t(i)].lo), to_vec3(pb[size_t(i)].hi)};
                    (k[a] <= b ? l : r).extend(box);
                    (k[a] <= b ? nl : nr)++;
                }
                if (nl == 0 || nr == 0) continue;
                best = std::min(best, l.half_area() * cost(nl) + r.half_area() * cost(nr));
            }
        }
        REQUIRE(s.axis >= 0);
        CHECK(s.cost == doctest::Approx(best).epsilon(1e-5));

        // Partition: std::partition's order, and each side's bounds as recomputed.
        std::vector<uint32_t> ref = ord;
        auto goes_left = [&](uint32_t i) {
            alignas(16) int k[4];
            _mm_store_si128(reinterpret_cast<__m128i*>(k), bin_of(centroid(pb[i]), f));
            return k[s.axis] <= s.bin;
        };
        const uint32_t ref_mid =
            uint32_t(std::partition(ref.begin(), ref.end(), goes_left) - ref.begin());
        Bounds left, right;
        const uint32_t mid =
            partition(pb.data(), ord.data(), 0, uint32_t(n), bins, f, s, left, right);
        CHECK(mid == ref_mid);
        CHECK(ord == ref);
        Aabb lb, rb;
        for (uint32_t i = 0; i < uint32_t(n); ++i)
            (i < mid ? lb : rb).extend(Aabb{to_vec3(pb[ord[i]].lo), to_vec3(pb[ord[i]].hi)});
        CHECK((to_vec3(left.lo) == lb.lo && to_vec3(left.hi) == lb.hi));
        CHECK((to_vec3(right.lo) == rb.lo && to_vec3(right.hi) == rb.hi));
    }
}

TEST_CASE("bvh build stages: the median split halves a node along its largest centroid axis") {
    using namespace bvh_build;
    Rng rng(5);
    std::vector<BuildBox> pb = stage_boxes(rng, 501);
    std::vector<uint32_t> ord(pb.size());
    for (size_t i = 0; i < ord.size(); ++i) ord[i] = uint32_t(i);
    Bounds all;
    for (const BuildBox& b : pb) all.add(b, centroid(b));
    const Vec3 clo = to_vec3(all.clo), ext = to_vec3(all.chi) - clo;
    const int axis = Aabb{clo, clo + ext}.largest_axis();
    Bounds left, right;
    const uint32_t mid =
        median_split(pb.data(), ord.data(), 0, uint32_t(pb.size()), clo, ext, left, right);
    CHECK(mid == 250);
    float left_max = -kInfinity, right_min = kInfinity;
    for (uint32_t i = 0; i < uint32_t(pb.size()); ++i) {
        const float c = centroid3(pb[ord[i]])[axis];
        (i < mid ? left_max : right_min) = i < mid ? std::max(left_max, c) : std::min(right_min, c);
    }
    CHECK(left_max <= right_min);
}
