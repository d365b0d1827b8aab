// Geometry: hits at known points, no self-intersection after spawning, far and huge spheres,
// and light sampling densities that integrate to the solid angle.
#include <doctest/doctest.h>

#include <array>
#include <bit>
#include <functional>
#include <limits>

#include "ntraycer/core/frame.h"
#include "ntraycer/core/inline.h"
#include "ntraycer/core/rng.h"
#include "ntraycer/core/sampling.h"
#include "ntraycer/core/spawn.h"
#include "ntraycer/geometry/quad.h"
#include "ntraycer/geometry/triangle4.h"
#include "test_util.h"

using namespace ntraycer;

TEST_CASE("geometry: triangle and quad hits at known points and respect the t interval") {
    Triangle t{Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)};
    Hit h;
    REQUIRE(t.intersect(Ray{Vec3(0.25f, 0.25f, 1), Vec3(0, 0, -1)}, h));
    CHECK(h.t == doctest::Approx(1.f));
    CHECK(t.point(h.u, h.v).x == doctest::Approx(0.25f));
    CHECK(t.normal() == Vec3(0, 0, 1));
    CHECK_FALSE(t.intersect(Ray{Vec3(0.75f, 0.75f, 1), Vec3(0, 0, -1)}, h));
    CHECK_FALSE(t.intersect(Ray{Vec3(0.25f, 0.25f, 1), Vec3(0, 0, -1), 0.f, 0.5f}, h));
    Quad q{Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(0, 3, 0)};
    REQUIRE(q.intersect(Ray{Vec3(1.9f, 2.9f, -2), Vec3(0, 0, 1)}, h));
    CHECK(h.t == doctest::Approx(2.f));
    CHECK(h.u == doctest::Approx(0.95f));
    CHECK(h.v == doctest::Approx(2.9f / 3.f));
    CHECK_FALSE(q.intersect(Ray{Vec3(2.1f, 1, -2), Vec3(0, 0, 1)}, h));
    CHECK(q.area() == doctest::Approx(6.f));
}

TEST_CASE("geometry: a 1 mm sphere seen from 10 km and a planet-sized ground sphere") {
    Sphere tiny{Vec3(1e4f, 0, 0), 1e-3f};
    Hit h;
    REQUIRE(tiny.intersect(Ray{Vec3(0.f), Vec3(1, 0, 0)}, h));
    CHECK(h.t == doctest::Approx(1e4 - 1e-3).epsilon(1e-6));
    Sphere planet{Vec3(0, -6.371e6f, 0), 6.371e6f};
    REQUIRE(planet.intersect(Ray{Vec3(0, 2, 0), Vec3(0.3f, -1, 0)}, h));
    Vec3 p = planet.surface_point(Ray{Vec3(0, 2, 0), Vec3(0.3f, -1, 0)}.at(h.t));
    CHECK(p.y == doctest::Approx(0.f).epsilon(1e-2));
    CHECK(h.t == doctest::Approx(2.0).epsilon(1e-3));
}

TEST_CASE("geometry: rays spawned from a hit point do not hit their own surface") {
    Rng rng(7);
    int self_hits = 0;
    for (float scale : {1e-3f, 1.f, 1e3f, 1e5f}) {
        Vec3 off(scale * 3.f, -scale * 2.f, scale * 5.f);
        Triangle t{off + scale * Vec3(0, 0, 0), off + scale * Vec3(1, 0.2f, 0),
                   off + scale * Vec3(0.1f, 1, 0.3f)};
        Quad q{off, scale * Vec3(1, 0, 0.1f), scale * Vec3(0, 1, -0.2f)};
        Sphere s{off, scale};
        for (int i = 0; i < 2000; ++i) {
            Vec3 o =
                off + scale * (Vec3(rng.next_float(), rng.next_float(), 2.f + rng.next_float()));
            Vec2 u(rng.next_float(), rng.next_float());
            Vec3 dir = sample_uniform_sphere(Vec2(rng.next_float(), rng.next_float()));
            // Triangle
            Vec3 et, eq;
            Vec3 pt = t.sample_area(u, &et);
            Hit h;
            if (t.intersect(spawn_ray(pt, et, t.normal(), dir), h)) ++self_hits;
            // Quad
            Vec3 pq = q.sample_area(u, &eq);
            if (q.intersect(spawn_ray(pq, eq, q.normal(), dir), h)) ++self_hits;
            // Sphere, leaving outward: no hit at all.
            Vec3 n = sample_uniform_sphere(u);
            Vec3 ps = s.surface_point(s.center + s.radius * n);
            Vec3 out = glm::dot(dir, n) > 0 ? dir : -dir;
            Vec3 es = s.point_error(ps);
            if (s.intersect(spawn_ray(ps, es, n, out), h)) ++self_hits;
            // Sphere, entering: the hit is the far side, a chord away, never the start point.
            if (s.intersect(spawn_ray(ps, es, n, -out), h)) {
                float chord = 2.f * s.radius * std::abs(glm::dot(out, n));
                if (h.t < 0.5f * chord) ++self_hits;
            }
            (void)o;
        }
    }
    CHECK(self_hits == 0);
}

TEST_CASE("geometry: rays leaving a large axis-aligned floor near its middle never hit it") {
    // The spawn offset covers the hit point's error, which is 0 across an axis-aligned plane; the
    // intersection tests round over the whole primitive (vertices 50 units away), so without the
    // conservative t bound of watertight_t_error this ray, 1.5e-6 above the floor of the
    // light_tiny scene going up, was reported hitting the floor at t = 7.8e-7.
    const Quad q{Vec3(-50, 0, -50), Vec3(0, 0, 100), Vec3(100, 0, 0)};
    const Triangle t0{Vec3(-50, 0, -50), Vec3(-50, 0, 50), Vec3(50, 0, 50)};
    const Triangle t1{Vec3(-50, 0, -50), Vec3(50, 0, 50), Vec3(50, 0, -50)};
    Hit h;
    const Ray known{Vec3(-0.936264038f, 1.4760052e-06f, 3.09540558f),
                    Vec3(0.936278462f, 1.9999975f, -3.09540534f), 0.f, 0.999899983f};
    CHECK_FALSE(q.intersect(known, h));
    CHECK_FALSE(t0.intersect(known, h));
    Rng rng(11);
    int self_hits = 0, group_self_hits = 0;
    for (float scale : {1e-2f, 1.f, 1e3f}) {
        for (int i = 0; i < 20000; ++i) {
            // A point on the floor within 5 % of its size from the middle, and an upward direction.
            const Vec3 p = scale * Vec3(5.f * (2.f * rng.next_float() - 1.f), 0.f,
                                        5.f * (2.f * rng.next_float() - 1.f));
            Vec3 d = sample_uniform_sphere(Vec2(rng.next_float(), rng.next_float()));
            d.y = std::abs(d.y);
            const Ray r = spawn_ray(p, Vec3(0.f), Vec3(0, 1, 0), d);
            const Quad qs{scale * q.origin, scale * q.u, scale * q.v};
            const Triangle a{scale * t0.p0, scale * t0.p1, scale * t0.p2};
            const Triangle b{scale * t1.p0, scale * t1.p1, scale * t1.p2};
            self_hits += qs.intersect(r, h) + a.intersect(r, h) + b.intersect(r, h);
            const Triangle* g[4] = {&a, &b, &a, &b};
            group_self_hits += intersect_triangles4(g, 4, ShearedRay(r), r).lane >= 0;
        }
    }
    CHECK(self_hits == 0);
    CHECK(group_self_hits == 0);
}

TEST_CASE("geometry: no acne on ground spheres whose centre is far from the shading point") {
    // The "Ray Tracing in One Weekend" ground (r = 1000 at y = -1000) and a planet: points near
    // the top have small coordinates but carry the rounding error of the centre's magnitude.
    Rng rng(3);
    int self_hits = 0;
    for (float r : {1000.f, 6.371e6f}) {
        Sphere s{Vec3(0.f, -r, 0.f), r};
        for (int i = 0; i < 20000; ++i) {
            Vec3 o(20.f * rng.next_float() - 10.f, 1.f + rng.next_float(),
                   20.f * rng.next_float() - 10.f);
            Vec3 target(20.f * rng.next_float() - 10.f, 0.f, 20.f * rng.next_float() - 10.f);
            Ray ray{o, target - o};
            Hit h;
            if (!s.intersect(ray, h)) continue;
            Vec3 p = s.surface_point(ray.at(h.t));
            Vec3 n = glm::normalize(p - s.center);
            Vec3 dir = sample_cosine_hemisphere(Vec2(rng.next_float(), rng.next_float()));
            Vec3 w = Frame::from_z(n).to_world(dir);
            if (s.intersect(spawn_ray(p, s.point_error(p), n, w), h)) ++self_hits;
        }
    }
    CHECK(self_hits == 0);
}

static void check_solid_angle(const char* what, double expected,
                              const std::function<float(Rng&)>& inv_pdf_sample) {
    Rng rng(99);
    const int n = 200000;
    double sum = 0, sum2 = 0;
    for (int i = 0; i < n; ++i) {
        double v = inv_pdf_sample(rng);
        sum += v;
        sum2 += v * v;
    }
    double mean = sum / n, se = std::sqrt(std::max(0.0, sum2 / n - mean * mean) / n);
    INFO(what << ": E[1/pdf] = " << mean << " +- " << se << ", expected " << expected);
    CHECK(std::abs(mean - expected) < 4.5 * se + 1e-6 * expected);  // 4.5 sigma: p < 1e-5
}

TEST_CASE("geometry: light sampling densities integrate to the subtended solid angle") {
    // Quad of side a seen on-axis from distance d: solid angle 4 asin(a^2 / (a^2 + 4 d^2)).
    const float a = 2.f, dist = 1.5f;
    Quad q{Vec3(-1, -1, 0), Vec3(2, 0, 0), Vec3(0, 2, 0)};
    Vec3 ref(0, 0, dist);
    check_solid_angle("quad", 4.0 * std::asin(a * a / (a * a + 4.0 * dist * dist)), [&](Rng& rng) {
        Vec3 p = q.sample_area(Vec2(rng.next_float(), rng.next_float()));
        Vec3 d = p - ref;
        float cosl = std::abs(glm::dot(glm::normalize(d), q.normal()));
        return cosl / (glm::dot(d, d) * (1.f / q.area()));
    });
    // Sphere from outside: cone sampling; every sample lies on the sphere and pdf() agrees.
    Sphere s{Vec3(0, 0, 0), 1.f};
    Vec3 out(0, 0, 3);
    double cos_max = std::sqrt(1.0 - 1.0 / 9.0);
    int off_surface = 0, pdf_mismatch = 0;
    check_solid_angle("sphere outside", 2 * M_PI * (1 - cos_max), [&](Rng& rng) {
        LightSample ls = s.sample(out, Vec2(rng.next_float(), rng.next_float()));
        if (std::abs(glm::length(ls.p) - 1.f) > 1e-4f) ++off_surface;
        if (std::abs(s.pdf(out, ls.p, ls.n) - ls.pdf) > 1e-4f * ls.pdf) ++pdf_mismatch;
        return 1.f / ls.pdf;
    });
    CHECK(off_surface == 0);
    CHECK(pdf_mismatch == 0);
    // Sphere from inside: area sampling converted to solid angle covers all 4 pi.
    Vec3 in(0.3f, -0.2f, 0.1f);
    check_solid_angle("sphere inside", 4 * M_PI, [&](Rng& rng) {
        LightSample ls = s.sample(in, Vec2(rng.next_float(), rng.next_float()));
        return ls.pdf > 0 ? 1.f / ls.pdf : 0.f;
    });
    // A tiny, far sphere: the small-cone branch stays accurate.
    Sphere far{Vec3(0, 0, 0), 1e-3f};
    Vec3 ref_far(0, 0, 100);
    double sin2 = 1e-6 / 1e4;
    check_solid_angle("tiny far sphere", 2 * M_PI * (1 - std::sqrt(1 - sin2)), [&](Rng& rng) {
        return 1.f / far.sample(ref_far, Vec2(rng.next_float(), rng.next_float())).pdf;
    });
}

namespace {

/// Closed icosphere-like mesh: an octahedron subdivided n times and pushed onto the unit sphere.
std::vector<Triangle> closed_sphere_mesh(int n) {
    std::vector<std::array<Vec3, 3>> tris = {{Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)},
                                             {Vec3(0, 1, 0), Vec3(-1, 0, 0), Vec3(0, 0, 1)},
                                             {Vec3(-1, 0, 0), Vec3(0, -1, 0), Vec3(0, 0, 1)},
                                             {Vec3(0, -1, 0), Vec3(1, 0, 0), Vec3(0, 0, 1)},
                                             {Vec3(0, 1, 0), Vec3(1, 0, 0), Vec3(0, 0, -1)},
                                             {Vec3(-1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, -1)},
                                             {Vec3(0, -1, 0), Vec3(-1, 0, 0), Vec3(0, 0, -1)},
                                             {Vec3(1, 0, 0), Vec3(0, -1, 0), Vec3(0, 0, -1)}};
    for (int k = 0; k < n; ++k) {
        std::vector<std::array<Vec3, 3>> next;
        for (auto& t : tris) {
            Vec3 a = glm::normalize(t[0] + t[1]), b = glm::normalize(t[1] + t[2]),
                 c = glm::normalize(t[2] + t[0]);
            next.push_back({t[0], a, c});
            next.push_back({a, t[1], b});
            next.push_back({c, b, t[2]});
            next.push_back({a, b, c});
        }
        tris = next;
    }
    std::vector<Triangle> out;
    for (auto& t : tris)
        out.push_back(
            Triangle{t[0] * 3.7f + Vec3(0.3f), t[1] * 3.7f + Vec3(0.3f), t[2] * 3.7f + Vec3(0.3f)});
    return out;
}

}  // namespace

TEST_CASE("geometry: a ray exactly on a single triangle's edge or vertex hits it from both faces") {
    // The triangle lies in z = 0 with dyadic coordinates, and every ray's shear is exact, so the
    // edge function of the edge the ray meets is exactly 0: the test must count it as inside
    // for either winding as seen by the ray (all edge functions >= 0, or all <= 0).
    const Triangle tri{Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)};
    const Vec3 targets[] = {{0.5f, 0, 0},   {0, 0.5f, 0},     {0.5f, 0.5f, 0}, {0.25f, 0.75f, 0},
                            {0, 0, 0},      {1, 0, 0},        {0, 1, 0},       {0.25f, 0, 0},
                            {0, 0.125f, 0}, {0.75f, 0.25f, 0}};
    const Vec3 slants[] = {{0, 0, 1}, {0.5f, 0, 1}, {0, 0.25f, 1}, {0.5f, -0.5f, 1}};
    int rays = 0, misses = 0;
    for (const Vec3& target : targets)
        for (const Vec3& s : slants)
            for (float side : {1.f, -1.f}) {  // from above (front) and from below (back)
                const Vec3 dir(s.x, s.y, -side * s.z);
                const Vec3 origin = target - dir;  // t = 1 at the target
                Hit h;
                ++rays;
                if (!tri.intersect(Ray{origin, dir}, h)) {
                    ++misses;
                    MESSAGE("missed: target (" << target.x << ", " << target.y << "), direction ("
                                               << dir.x << ", " << dir.y << ", " << dir.z << ")");
                } else {
                    CHECK(h.t == doctest::Approx(1.f).epsilon(1e-6));
                }
            }
    CHECK(rays == 80);
    CHECK(misses == 0);
    // Just outside each edge (by one float step of the target) is a miss from both faces.
    for (float side : {1.f, -1.f}) {
        Hit h;
        const Vec3 dir(0, 0, -side);
        CHECK_FALSE(tri.intersect(Ray{Vec3(0.5f, -1e-7f, side), dir}, h));
        CHECK_FALSE(tri.intersect(Ray{Vec3(-1e-7f, 0.5f, side), dir}, h));
        CHECK_FALSE(tri.intersect(Ray{Vec3(0.5f, std::nextafter(0.5f, 1.f), side), dir}, h));
    }
}

TEST_CASE("geometry: rays aimed exactly at shared vertices and edges of a closed mesh always hit") {
    std::vector<Triangle> mesh = closed_sphere_mesh(4);  // 2048 triangles
    Rng rng(21);
    int misses = 0, aimed = 0;
    auto hits_any = [&](const Ray& r) {
        Hit h;
        for (const auto& t : mesh)
            if (t.intersect(r, h)) return true;
        return false;
    };
    for (size_t i = 0; i < mesh.size(); i += 3) {
        const Triangle& t = mesh[i];
        const Vec3 targets[] = {t.p0, t.p1, t.p2, 0.5f * (t.p0 + t.p1),
                                t.p1 + 0.25f * (t.p2 - t.p1)};
        for (const Vec3& target : targets) {
            // From outside, on a line that crosses the surface at the target and goes on inside
            // (a ray that only grazes a convex surface may legitimately miss it).
            Vec3 o = target + 4.f * (target - Vec3(0.3f)) +
                     0.5f * sample_uniform_sphere(Vec2(rng.next_float(), rng.next_float()));
            ++aimed;
            if (!hits_any(Ray{o, target - o})) ++misses;
            // From inside, too: a closed mesh has no way out.
            if (!hits_any(Ray{Vec3(0.3f), target - Vec3(0.3f)})) ++misses;
        }
    }
    INFO(misses << " misses of " << 2 * aimed << " rays");
    CHECK(misses == 0);
    // A closed box of six quads, aimed at its corners and edges from outside and inside.
    std::vector<Quad> box = {{Vec3(0, 0, 0), Vec3(0, 2, 0), Vec3(2, 0, 0)},
                             {Vec3(0, 0, 2), Vec3(2, 0, 0), Vec3(0, 2, 0)},
                             {Vec3(0, 0, 0), Vec3(0, 0, 2), Vec3(0, 2, 0)},
                             {Vec3(2, 0, 0), Vec3(0, 2, 0), Vec3(0, 0, 2)},
                             {Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(0, 0, 2)},
                             {Vec3(0, 2, 0), Vec3(0, 0, 2), Vec3(2, 0, 0)}};
    int box_misses = 0;
    for (int i = 0; i < 2000; ++i) {
        Vec3 corner(float(i & 1) * 2.f, float((i >> 1) & 1) * 2.f, float((i >> 2) & 1) * 2.f);
        Vec3 target = corner;
        int axis = i % 3;
        target[axis] = 2.f * rng.next_float();  // somewhere along an edge through the corner
        Vec3 outside = target + 4.f * (target - Vec3(1.f)) +
                       0.5f * sample_uniform_sphere(Vec2(rng.next_float(), rng.next_float()));
        for (Vec3 o : {outside, Vec3(1.f)}) {
            Hit h;
            bool hit = false;
            for (const auto& q : box) hit = q.intersect(Ray{o, target - o}, h) || hit;
            box_misses += !hit;
        }
    }
    CHECK(box_misses == 0);
}

TEST_CASE(
    "geometry: the four-wide triangle test returns the scalar loop's hit, bit for bit (also from a "
    "block's lanes)") {
    // Random groups of 1-4 triangles of a closed mesh, rays at random points and exactly at
    // shared vertices and edges (where edge functions come out 0 and the scalar test recomputes
    // them in double), and groups that repeat one triangle (equal distances: the later wins).
    std::vector<Triangle> mesh = closed_sphere_mesh(3);
    Rng rng(5);
    int compared = 0, hits = 0, zero_edge_rays = 0;
    for (int i = 0; i < 40000; ++i) {
        const int n = 1 + int(rng.next_u32() % 4);
        const Triangle* g[4];
        for (int l = 0; l < n; ++l) g[l] = &mesh[rng.next_u32() % mesh.size()];
        if (i % 7 == 0 && n > 1) g[n - 1] = g[0];
        const Triangle& aim = *g[rng.next_u32() % uint32_t(n)];
        float b1 = rng.next_float(), b2 = rng.next_float() * (1.f - b1);
        Vec3 target = i % 3 == 0   ? aim.p1
                      : i % 3 == 1 ? 0.5f * (aim.p0 + aim.p2)
                                   : aim.point(b1, b2);
        if (i % 3 != 2) ++zero_edge_rays;
        Vec3 o = i % 2 ? Vec3(0.3f)
                       : target * 3.f +
                             0.5f * sample_uniform_sphere(Vec2(rng.next_float(), rng.next_float()));
        Ray ray{o, target - o, 0.f, i % 5 == 0 ? 0.5f : kInfinity};
        const ShearedRay sr(ray);
        // Scalar loop, as the leaves ran it before: t <= tmax, so the later of equal hits wins.
        Ray r = ray;
        int lane = -1;
        Hit h, best;
        for (int l = 0; l < n; ++l)
            if (g[l]->intersect(sr, r, h)) {
                r.tmax = h.t;
                best = h;
                lane = l;
            }
        Hit4 h4 = intersect_triangles4(g, n, sr, ray);
        ++compared;
        REQUIRE(h4.lane == lane);
        if (lane >= 0) {
            ++hits;
            CHECK(h4.t == best.t);
            CHECK(h4.b1 == best.u);
            CHECK(h4.b2 == best.v);
        }
        CHECK((intersect_triangles4<true>(g, n, sr, ray).lane >= 0) == (lane >= 0));
        // The same group at lanes [l0, l0 + n) of a block whose other lanes hold other
        // triangles, which the lane mask leaves out.
        TriangleBlock block;
        const int l0 = int(rng.next_u32() % uint32_t(5 - n));
        for (int l = 0; l < 4; ++l)
            block.set(l, l >= l0 && l < l0 + n ? *g[l - l0] : mesh[rng.next_u32() % mesh.size()]);
        const Hit4 hb = intersect_triangle_block(block, ((1 << n) - 1) << l0, sr, ray);
        REQUIRE(hb.lane == (lane >= 0 ? l0 + lane : -1));
        if (lane >= 0) {
            CHECK(hb.t == best.t);
            CHECK(hb.b1 == best.u);
            CHECK(hb.b2 == best.v);
        }
        CHECK((intersect_triangle_block<true>(block, ((1 << n) - 1) << l0, sr, ray).lane >= 0) ==
              (lane >= 0));
    }
    INFO(compared << " groups, " << hits << " hits, " << zero_edge_rays
                  << " rays at vertices or edges");
    CHECK(hits > compared / 4);
}

namespace {

/// The AVX2 tests, called from code compiled for AVX2.
[[gnu::noinline]] NT_TARGET_AVX2 Hit4 blocks8_avx2(const TriangleBlock* b, int live,
                                                   const ShearedRay& sr, const Ray& ray,
                                                   bool any_hit) {
    return any_hit ? intersect_triangle_blocks8<true>(b, live, sr, ray)
                   : intersect_triangle_blocks8<false>(b, live, sr, ray);
}
/// The last hit reported by intersect_triangle_slots (the closest), as slot and Hit4, with the
/// AVX2 loop or the baseline's.
template <typename Isa>
[[gnu::noinline]] NT_TARGET_AVX2 bool slots_with(Isa isa, const TriangleBlock* blocks, uint32_t s0,
                                                 uint32_t s1, const ShearedRay& sr, const Ray& ray,
                                                 bool any_hit, uint32_t& slot, Hit4& h) {
    slot = ~0u;
    Ray r = ray;
    auto on_hit = [&](const Hit4& h4, uint32_t base) {
        slot = base + uint32_t(h4.lane);
        h = h4;
        r.tmax = h4.t;
    };
    return any_hit ? intersect_triangle_slots<true>(isa, blocks, s0, s1, sr, r, on_hit)
                   : intersect_triangle_slots<false>(isa, blocks, s0, s1, sr, r, on_hit);
}

}  // namespace

TEST_CASE(
    "geometry: the eight-wide AVX2 test over two blocks returns the scalar loop's hit, bit for "
    "bit") {
    if (!__builtin_cpu_supports("avx2")) {
        MESSAGE("this CPU has no AVX2: only the four-wide test runs here");
        return;
    }
    // Random lane masks of two blocks of a closed mesh's triangles, rays at random points and
    // exactly at shared vertices and edges (edge functions 0: the scalar fallback), and blocks
    // that repeat a triangle of the first block in the second (equal distances: the later
    // lane wins, across the two blocks).
    std::vector<Triangle> mesh = closed_sphere_mesh(3);
    Rng rng(8);
    int compared = 0, hits = 0, second_block_hits = 0, slot_runs = 0;
    for (int i = 0; i < 40000; ++i) {
        TriangleBlock b[2];
        Triangle tri[8];
        for (int l = 0; l < 8; ++l) tri[l] = mesh[rng.next_u32() % mesh.size()];
        if (i % 5 == 0) tri[4 + rng.next_u32() % 4] = tri[rng.next_u32() % 4];
        for (int l = 0; l < 8; ++l) b[l / 4].set(l % 4, tri[l]);
        const int live = 1 + int(rng.next_u32() % 255u);
        const Triangle& aim = tri[rng.next_u32() % 8];
        float b1 = rng.next_float(), b2 = rng.next_float() * (1.f - b1);
        Vec3 target = i % 3 == 0   ? aim.p2
                      : i % 3 == 1 ? 0.5f * (aim.p0 + aim.p1)
                                   : aim.point(b1, b2);
        Vec3 o = i % 2 ? Vec3(0.3f)
                       : target * 3.f +
                             0.5f * sample_uniform_sphere(Vec2(rng.next_float(), rng.next_float()));
        Ray ray{o, target - o, 0.f, i % 7 == 0 ? 0.5f : kInfinity};
        const ShearedRay sr(ray);
        Ray r = ray;
        int lane = -1, first = -1;
        Hit h, best;
        for (int l = 0; l < 8; ++l) {
            if (!((live >> l) & 1)) continue;
            Ray any = ray;
            if (first < 0 && tri[l].intersect(sr, any, h)) first = l;
            if (tri[l].intersect(sr, r, h)) {
                r.tmax = h.t;
                best = h;
                lane = l;
            }
        }
        const Hit4 h8 = blocks8_avx2(b, live, sr, ray, false);
        ++compared;
        REQUIRE(h8.lane == lane);
        if (lane >= 0) {
            ++hits;
            second_block_hits += lane >= 4;
            CHECK(h8.t == best.t);
            CHECK(h8.b1 == best.u);
            CHECK(h8.b2 == best.v);
        }
        CHECK(blocks8_avx2(b, live, sr, ray, true).lane == first);
        // The AVX2 loop over a run of slots (eight-wide where the run reaches into the next
        // block) against the baseline's four-wide loop, for a run within the two blocks.
        const uint32_t s0 = rng.next_u32() % 8, s1 = s0 + 1 + rng.next_u32() % (8 - s0);
        uint32_t slot_a, slot_b;
        Hit4 ha, hb;
        const bool a = slots_with(SimdAvx2{}, b, s0, s1, sr, ray, false, slot_a, ha);
        const bool c = slots_with(SimdSse{}, b, s0, s1, sr, ray, false, slot_b, hb);
        REQUIRE(a == c);
        if (a) {
            ++slot_runs;
            CHECK(slot_a == slot_b);
            CHECK(ha.t == hb.t);
            CHECK(ha.b1 == hb.b1);
            CHECK(ha.b2 == hb.b2);
        }
        CHECK(slots_with(SimdAvx2{}, b, s0, s1, sr, ray, true, slot_a, ha) == a);
        CHECK(slots_with(SimdSse{}, b, s0, s1, sr, ray, true, slot_b, hb) == a);
    }
    INFO(compared << " block pairs, " << hits << " hits (" << second_block_hits
                  << " in the second block), " << slot_runs << " runs of slots hit");
    CHECK(hits > compared / 4);
    CHECK(second_block_hits > hits / 4);
    CHECK(slot_runs > compared / 8);
}

namespace {

/// |got - want| in units of the float spacing at want (an exact zero must come out as zero).
double ulps(float got, double want) {
    const float w = float(want);
    if (w == 0.f) return got == 0.f ? 0.0 : 1e9;
    const double spacing = double(std::nextafter(std::abs(w), kInfinity)) - double(std::abs(w));
    return std::abs(double(got) - want) / spacing;
}

}  // namespace

TEST_CASE(
    "sampling: sincos_quarter is within 1.5 ulp of sin and cos, and the disk map keeps its "
    "points") {
    // The polynomials on [-pi/4, pi/4] against double sin and cos of the same float (measured
    // 0.77 and 1.23 ulp by tools/fit_sincos.py), at 2,000,001 evenly spaced points.
    double worst_s = 0, worst_c = 0;
    const int n = 2000000;
    for (int i = 0; i <= n; ++i) {
        const float x = float(-kPi / 4 + (kPi / 2) * (double(i) / n));
        const SinCos sc = sincos_quarter(x);
        if (x != 0.f) worst_s = std::max(worst_s, ulps(sc.s, std::sin(double(x))));
        worst_c = std::max(worst_c, ulps(sc.c, std::cos(double(x))));
    }
    INFO("sin " << worst_s << " ulp, cos " << worst_c << " ulp");
    CHECK(worst_s <= 1.5);
    CHECK(worst_c <= 1.5);
    // The concentric map against the same map in double with libm's cos and sin: the same
    // points, within 4e-7 (both branches, the corners and the axes).
    Rng rng(21);
    double worst = 0;
    for (int i = 0; i < 200000; ++i) {
        Vec2 u(rng.next_float(), rng.next_float());
        if (i < 9) u = Vec2(float(i % 3) * 0.5f, float(i / 3) * 0.5f);
        const Vec2 p = sample_concentric_disk(u);
        const double ox = 2.0 * u.x - 1.0, oy = 2.0 * u.y - 1.0;
        double rx = 0, ry = 0;
        if (ox != 0 || oy != 0) {
            const bool first = std::abs(ox) > std::abs(oy);
            const double r = first ? ox : oy;
            const double theta = first ? (kPi / 4) * (oy / ox) : kPi / 2 - (kPi / 4) * (ox / oy);
            rx = r * std::cos(theta), ry = r * std::sin(theta);
        }
        worst = std::max(worst, std::max(std::abs(p.x - rx), std::abs(p.y - ry)));
    }
    INFO("disk map: largest difference " << worst);
    CHECK(worst <= 4e-7);
}

TEST_CASE("sampling: sincos_turn is within 2 ulp of sin and cos of 2 pi u, relative even near 0") {
    // Every u = i / 2^22 (the quarter-turn boundaries, the octant midpoints and the ends among
    // them) and 200,000 random ones, against double sin and cos of 2 pi u. The bound is the sum
    // of the remainder's rounding (0.5 ulp), float pi / 2's (0.25) and the polynomials' error
    // (1.23): measured 1.94.
    double worst_s = 0, worst_c = 0;
    Rng rng(23);
    auto check = [&](float u) {
        const SinCos sc = sincos_turn(u);
        const double a = 2.0 * 3.14159265358979323846 * double(u);
        // sin(2 pi u) is 0 exactly only at u = 0, 1/2, 1 (and cos at 1/4, 3/4): there the
        // result must be a zero as well.
        const bool s_zero = u == 0.f || u == 0.5f || u == 1.f, c_zero = u == 0.25f || u == 0.75f;
        worst_s = std::max(worst_s, s_zero ? (sc.s == 0.f ? 0.0 : 1e9) : ulps(sc.s, std::sin(a)));
        worst_c = std::max(worst_c, c_zero ? (sc.c == 0.f ? 0.0 : 1e9) : ulps(sc.c, std::cos(a)));
    };
    for (int i = 0; i <= (1 << 22); ++i) check(float(i) * 0x1p-22f);
    for (int i = 0; i < 200000; ++i) check(rng.next_float());
    INFO("sin " << worst_s << " ulp, cos " << worst_c << " ulp");
    CHECK(worst_s <= 2.0);
    CHECK(worst_c <= 2.0);
}

TEST_CASE("geometry: next_float_up/down equal std::nextafter on every kind of float") {
    std::vector<float> vals = {0.f,
                               -0.f,
                               1.f,
                               -1.f,
                               0x1p-149f,
                               -0x1p-149f,
                               0x1p-126f,
                               -0x1p-126f,
                               std::numeric_limits<float>::max(),
                               -std::numeric_limits<float>::max(),
                               kInfinity,
                               -kInfinity};
    Rng rng(5);
    while (vals.size() < 200000) {
        const float v = std::bit_cast<float>(rng.next_u32());
        if (!std::isnan(v)) vals.push_back(v);
    }
    int wrong = 0;
    for (float v : vals) {
        wrong += std::bit_cast<uint32_t>(next_float_up(v)) !=
                 std::bit_cast<uint32_t>(std::nextafter(v, kInfinity));
        wrong += std::bit_cast<uint32_t>(next_float_down(v)) !=
                 std::bit_cast<uint32_t>(std::nextafter(v, -kInfinity));
    }
    CHECK(wrong == 0);
}

TEST_CASE("geometry: ShearedRay's branch-free axes and shears equal the branching formula's") {
    // The axis choice of Woop et al. as it was written with branches (the reference), against
    // the constructor's table lookups, for every combination of component magnitudes that tie
    // or not, both signs and zeros, NaN and infinity, and random directions.
    auto check = [](const Vec3& d, int& wrong) {
        const float ax = std::abs(d.x), ay = std::abs(d.y), az = std::abs(d.z);
        const int kz = ax > ay ? (ax > az ? 0 : 2) : (ay > az ? 1 : 2);
        const int cx = kz == 2 ? 0 : kz + 1, cy = cx == 2 ? 0 : cx + 1;
        const bool swapped = (&d.x)[kz] < 0.f;
        const int kx = swapped ? cy : cx, ky = swapped ? cx : cy;
        const Vec3 o(1.5f, -2.5f, 3.5f);
        const ShearedRay sr(Ray{o, d});
        bool ok = sr.kz() == kz && sr.kx() == kx && sr.ky() == ky && sr.swapped == swapped &&
                  sr.valid == ((&d.x)[kz] != 0.f) && sr.row_bytes[0] == uint32_t(cx) * 16 &&
                  sr.row_bytes[1] == uint32_t(cy) * 16 && sr.row_bytes[2] == uint32_t(kz) * 16 &&
                  sr.o_cyclic[0] == (&o.x)[cx] && sr.o_cyclic[1] == (&o.x)[cy] &&
                  sr.o_cyclic[2] == (&o.x)[kz];
        if (sr.valid) {
            const float* c = &d.x;
            auto same = [](float a, float b) {
                return std::bit_cast<uint32_t>(a) == std::bit_cast<uint32_t>(b);
            };
            ok = ok && same(sr.sx(), c[kx] / c[kz]) && same(sr.sy(), c[ky] / c[kz]) &&
                 same(sr.sz(), 1.f / c[kz]) && same(sr.sx_cyclic(), c[cx] / c[kz]) &&
                 same(sr.sy_cyclic(), c[cy] / c[kz]);
        }
        wrong += !ok;
    };
    const float vals[] = {
        0.f,  -0.f,      1.f,       -1.f,       2.f,
        -2.f, 0x1p-149f, kInfinity, -kInfinity, std::numeric_limits<float>::quiet_NaN()};
    int wrong = 0, n = 0;
    for (float x : vals)
        for (float y : vals)
            for (float z : vals) {
                check(Vec3(x, y, z), wrong);
                ++n;
            }
    Rng rng(9);
    for (int i = 0; i < 100000; ++i, ++n)
        check(Vec3(rng.next_float() - 0.5f, rng.next_float() - 0.5f, rng.next_float() - 0.5f),
              wrong);
    INFO(n << " directions");
    CHECK(wrong == 0);
}

TEST_CASE("geometry: the four-lane quad test returns the scalar quad test's hit, bit for bit") {
    // Random parallelograms (axis-aligned ones, skewed ones, thin ones, ones 1e6 from the
    // origin, degenerate ones with u parallel to v or zero), rays aimed at their corners and edge
    // midpoints (edge functions exactly 0: the double recomputation), the diagonal's midpoint
    // (the half switch), random points inside and outside, along axes and in the quad's plane.
    Rng rng(11);
    auto rnd = [&](float lo, float hi) { return lo + (hi - lo) * rng.next_float(); };
    auto rvec = [&](float s) { return Vec3(rnd(-s, s), rnd(-s, s), rnd(-s, s)); };
    int compared = 0, hits = 0, on_edges = 0, zero_lanes = 0;
    for (int i = 0; i < 60000; ++i) {
        Quad q;
        const int shape = i % 6;
        const float far = i % 11 == 0 ? 1e6f : 0.f;
        q.origin = rvec(2.f) + Vec3(far, 0.f, -far);
        if (shape == 0) {  // axis-aligned: exact zeros are common
            const int ax = int(rng.next_u32() % 3);
            q.u = Vec3(0.f), q.v = Vec3(0.f);
            q.u[(ax + 1) % 3] = std::floor(rnd(1.f, 4.f));
            q.v[(ax + 2) % 3] = std::floor(rnd(1.f, 4.f));
            q.origin = glm::floor(q.origin);
        } else if (shape == 1) {  // thin
            q.u = rvec(3.f), q.v = 1e-4f * rvec(1.f);
        } else if (shape == 2) {  // degenerate: v parallel to u, or zero
            q.u = rvec(2.f), q.v = i % 4 == 0 ? Vec3(0.f) : -0.5f * q.u;
        } else {
            q.u = rvec(2.f), q.v = rvec(2.f);
        }
        const QuadCorners qc(q);
        const int aim = int(rng.next_u32() % 5);
        const float s = rnd(0.f, 1.f), t = rnd(0.f, 1.f);
        Vec3 target;
        if (aim == 0)
            target = q.point(float(rng.next_u32() % 2), float(rng.next_u32() % 2));  // a corner
        else if (aim == 1)
            target = rng.next_u32() % 2 ? q.point(0.5f, float(rng.next_u32() % 2))
                                        : q.point(float(rng.next_u32() % 2), 0.5f);
        else if (aim == 2)
            target = q.point(0.5f, 0.5f);  // on the diagonal
        else if (aim == 3)
            target = q.point(s, t);
        else
            target = q.point(rnd(-0.5f, 1.5f), rnd(-0.5f, 1.5f));
        on_edges += aim <= 1;
        Vec3 o;
        const int from = int(rng.next_u32() % 4);
        if (from == 0)
            o = target + Vec3(0.f, 0.f, rnd(1.f, 5.f));  // along z
        else if (from == 1)
            o = target + q.u * rnd(-2.f, 2.f) + q.v * 0.5f;  // in the plane
        else
            o = target + rvec(5.f);
        Ray ray{o, from == 3 ? Vec3(0.f) + (target - o) * 1e-3f : target - o, 0.f,
                i % 5 == 0 ? 0.7f : kInfinity};
        if (i % 97 == 0) ray.d = Vec3(0.f);  // invalid ray
        const ShearedRay sr(ray);
        Hit hs, h4;
        const bool a = q.intersect(sr, ray, hs), b = intersect_quad(qc, sr, ray, h4);
        ++compared;
        REQUIRE(a == b);
        if (a) {
            ++hits;
            CHECK(std::bit_cast<uint32_t>(h4.t) == std::bit_cast<uint32_t>(hs.t));
            CHECK(std::bit_cast<uint32_t>(h4.u) == std::bit_cast<uint32_t>(hs.u));
            CHECK(std::bit_cast<uint32_t>(h4.v) == std::bit_cast<uint32_t>(hs.v));
        }
        // How often an edge function came out exactly 0 in float (the double path).
        if (sr.valid) {
            const Vec3 p[4] = {sr.project(q.origin), sr.project(q.origin + q.u),
                               sr.project(q.origin + q.u + q.v), sr.project(q.origin + q.v)};
            for (int k = 0; k < 4; ++k)
                zero_lanes += p[(k + 1) & 3].x * p[k].y - p[(k + 1) & 3].y * p[k].x == 0.f;
        }
    }
    INFO(compared << " rays, " << hits << " hits, " << on_edges << " at corners or edges, "
                  << zero_lanes << " edge functions exactly 0 in float");
    CHECK(hits > compared / 5);
    CHECK(zero_lanes > 1000);
}
