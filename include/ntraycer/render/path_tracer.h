#pragma once
/// Unidirectional path tracer with next event estimation and multiple importance sampling.
/// Path length counts segments: a camera ray that hits an emitter is depth 1; max_depth bounds
/// the segments of every contributing path, identically for all three strategies, so they
/// converge to the same image.
#include "ntraycer/core/frame.h"
#include "ntraycer/core/rng.h"
#include "ntraycer/core/sampling.h"
#include "ntraycer/core/spawn.h"
#include "ntraycer/scene/render_scene.h"

namespace ntraycer {

/// Per-task counters.
struct PathStats {
    uint64_t rays = 0;  ///< closest-hit and shadow rays traced
};

/// Depth from which Russian roulette may end a path.
inline constexpr int kRouletteDepth = 3;

/// Radiance arriving along `ray`, estimated with strategy Mode.
template <Integrator Mode>
Color trace_path(const RenderScene& scene, Ray ray, Rng& rng, int max_depth, PathStats& st) {
    Color L(0.f), beta(1.f);
    bool specular = true;  // the camera ray sees emitters with weight 1, like a delta bounce
    float prev_pdf = 0.f;
    Vec3 prev_p(0.f);
    const bool has_lights = !scene.lights.empty();
    for (int depth = 1;; ++depth) {
        Hit hit;
        ++st.rays;
        if (!scene.intersect(ray, hit)) {
            // Background: never light-sampled, so every strategy adds it in full.
            L += beta * scene.background_radiance(ray.d);
            break;
        }
        SurfacePoint sp = scene.surface(hit, ray);
        const Material& mat = scene.materials[sp.material];
        Vec3 wo_world = -glm::normalize(ray.d);
        bool front = glm::dot(wo_world, sp.ng) > 0.f;

        // Emission hit by the previous bounce, MIS-weighted against light sampling.
        if (sp.light >= 0) {
            Color le = emitted(mat, front);
            if (!is_black(le)) {
                float w = 1.f;
                if (!specular) {
                    if constexpr (Mode == Integrator::Nee) w = 0.f;
                    if constexpr (Mode == Integrator::Mis)
                        w = power_heuristic(prev_pdf,
                                            scene.light_pdf(sp.light, prev_p, sp.p, sp.ng));
                }
                L += beta * le * w;
            }
        }
        if (depth >= max_depth) break;

        // Shading frame on the side the ray arrives from.
        Frame frame = Frame::from_z(front ? sp.ns : -sp.ns);
        Vec3 wo = frame.to_local(wo_world);
        const bool delta = is_delta(mat);

        // Sample a light (next event estimation), MIS-weighted against BSDF sampling.
        if constexpr (Mode != Integrator::Bsdf) {
            float u_pick = rng.next_float();
            Vec2 u_light(rng.next_float(), rng.next_float());
            LightSample ls;
            Color le;
            if (has_lights && !delta && scene.sample_light(sp.p, u_pick, u_light, ls, le) &&
                !is_black(le)) {
                Vec3 wi = frame.to_local(ls.wi);
                Color f = eval(mat, wo, wi);
                if (!is_black(f)) {
                    ++st.rays;
                    if (!scene.occluded(spawn_segment(sp.p, sp.err, sp.ng, ls.p, ls.err, ls.n))) {
                        float w = 1.f;
                        if constexpr (Mode == Integrator::Mis)
                            w = power_heuristic(ls.pdf, pdf(mat, wo, wi));
                        L += beta * f * le * (w / ls.pdf);
                    }
                }
            }
        }

        // Sample the BSDF for the next direction.
        Vec2 u(rng.next_float(), rng.next_float());
        float uc = rng.next_float();
        BsdfSample bs;
        if (!sample(mat, wo, front, u, uc, bs)) break;
        beta *= bs.weight;
        if (is_black(beta)) break;
        specular = bs.delta;
        prev_pdf = bs.pdf;
        prev_p = sp.p;
        ray = spawn_ray(sp.p, sp.err, sp.ng, frame.to_world(bs.wi));

        // Russian roulette (unbiased: survivors are reweighted by 1/q).
        if (depth >= kRouletteDepth) {
            float q = std::min(max_component(beta), 0.95f);
            if (rng.next_float() >= q) break;
            beta /= q;
        }
    }
    return L;
}

}  // namespace ntraycer
