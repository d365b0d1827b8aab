// BVH: closest and any hit agree with brute force on random rays over random scenes.
#include <doctest/doctest.h>

#include "ntraycer/core/rng.h"
#include "test_util.h"

using namespace ntraycer;

namespace {

RenderScene random_scene(Rng& rng, int n, bool clustered) {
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
    return RenderScene::build(d);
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
            // Brute force over every primitive.
            Hit best;
            Ray br = ray;
            for (uint32_t k = 0; k < s.prims.size(); ++k) {
                Hit h;
                if (s.intersect_prim(s.prims[k], ShearedRay(br), br, h)) {
                    best = h;
                    best.prim = s.prims[k];
                    br.tmax = h.t;
                }
            }
            Ray r = ray;
            Hit h;
            bool hit = s.intersect(r, h);
            hits += hit;
            if (hit != best.prim.valid() ||
                (hit && (h.t != best.t || h.prim.bits != best.prim.bits)))
                ++mismatches;
            if (s.occluded(ray) != best.prim.valid()) ++mismatches;
        }
        INFO("scene " << scene_i << " with " << n << " primitives, " << hits << " hits");
        CHECK(mismatches == 0);
        if (n > 100) CHECK(hits > 300);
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
                for (uint32_t k = b; k < e; ++k) {
                    Hit h;
                    if (s.intersect_prim(s.prims[k], sr, r, h)) {
                        best = h;
                        best.prim = s.prims[k];
                        r.tmax = h.t;
                        any = true;
                    }
                }
                return any;
            };
        };
        Ray ra = ray, rb = ray;
        const bool a = s.bvh.traverse_sse<false>(ra, leaf(ha));
        const bool b = s.bvh.traverse_avx2<false>(rb, leaf(hb));
        ++compared;
        hits += a;
        if (a != b || (a && (ha.t != hb.t || ha.u != hb.u || ha.prim.bits != hb.prim.bits))) ++mismatches;
        Ray oa = ray, ob = ray;
        Hit ia, ib;
        if (s.bvh.traverse_sse<true>(oa, leaf(ia)) != s.bvh.traverse_avx2<true>(ob, leaf(ib))) ++mismatches;
    }
    INFO(compared << " rays, " << hits << " hits");
    CHECK(hits > 1000);
    CHECK(mismatches == 0);
}
