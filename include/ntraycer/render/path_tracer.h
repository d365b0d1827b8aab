#pragma once
/// Unidirectional path tracer with next event estimation and multiple importance sampling.
/// Path length counts segments: a camera ray that hits an emitter is depth 1; max_depth bounds
/// the segments of every contributing path, identically for all three strategies, so they
/// converge to the same image.
///
/// The tracer is a template on the strategy: the bsdf kernel has no light-sampling code. In a
/// scene without emitters the nee and mis kernels skip light sampling at run time and draw no
/// random numbers for it, so they give exactly the bsdf kernel's image, and the renderer runs the
/// bsdf kernel there (the render plan says so).
#include "ntraycer/core/frame.h"
#include "ntraycer/core/inline.h"
#include "ntraycer/core/rng.h"
#include "ntraycer/core/sampler.h"
#include "ntraycer/core/sampling.h"
#include "ntraycer/core/spawn.h"
#include "ntraycer/scene/render_scene.h"

namespace ntraycer {

/// Per-task counters.
struct PathStats {
    uint64_t rays = 0;  ///< closest-hit and shadow rays traced
};

/// What a camera path records for denoisers and compositors (--aov): the distance to its first
/// hit, the shading normal there (world space, turned to the viewer), and the albedo of the
/// first surface that is not a perfect mirror or glass, seen through the specular surfaces
/// before it (their tint multiplied in), the background's clamped colour where the path leaves
/// the scene first. Every value is finite; albedo lies in [0, 1].
struct FirstHit {
    Color albedo{0.f};
    Vec3 normal{0.f};          ///< zero where the camera ray hits nothing
    float depth = kInfinity;   ///< distance along the camera ray; infinite where it hits nothing
    Color tint{1.f};           ///< product of the specular bounces' weights, clamped to [0, 1]
    bool albedo_done = false;  ///< the albedo is recorded
};

/// Specular bounces a FirstHit's albedo follows before it takes the surface it is on.
inline constexpr int kAlbedoSpecularDepth = 4;

/// Depth from which Russian roulette may end a path.
inline constexpr int kRouletteDepth = 3;
/// The least spread (radians) of a ray's cone after a non-specular bounce: the textures it
/// meets are filtered over at least this angle (a diffuse bounce's directions spread far wider;
/// this keeps secondary texture lookups smooth without blurring what mirrors show).
inline constexpr float kRoughConeSpread = 0.05f;

/// What the path tracer handles at a hit: Full, everything; Plain, only the seed's four
/// materials, untextured and without vertex colours (RenderScene::plain_shading), so that its
/// kernel carries none of the code textures, the glTF material and its extensions need.
enum class Shading : uint8_t { Plain, Full };

/// Records what a FirstHit takes from a hit: depth and normal at the first, the albedo at the
/// first surface that is not specular (or after kAlbedoSpecularDepth specular ones).
template <MaterialSet S>
inline void record_first_hit(FirstHit& first, const Material& mat, const SurfacePoint& sp,
                             const Ray& ray, const Hit& hit, bool front, int depth) {
    if (depth == 1) {
        const float d = hit.t * glm::length(ray.d);
        first.depth = std::isfinite(d) ? d : 0.f;
        const Vec3 n = front ? sp.ns : -sp.ns;
        first.normal = std::isfinite(n.x) && std::isfinite(n.y) && std::isfinite(n.z)
                           ? glm::clamp(n, Vec3(-1.f), Vec3(1.f))
                           : Vec3(0.f);
    }
    if (!is_delta<S>(mat) || depth > kAlbedoSpecularDepth) {
        first.albedo = first.tint * denoise_albedo<S>(mat);
        first.albedo_done = true;
    }
}

/// Radiance arriving along `ray`, estimated with strategy Mode. Sh = Plain only for a scene
/// whose plain_shading is true.
template <Integrator Mode, typename Sampler, Shading Sh = Shading::Full>
NT_ALWAYS_INLINE inline Color trace_path(const RenderScene& scene, Ray ray, Sampler& rng,
                                         int max_depth, PathStats& st, const Effects& fx = {},
                                         float pixel_spread = 0.f, FirstHit* first = nullptr) {
    constexpr bool kMayLight = Mode != Integrator::Bsdf;
    constexpr bool kFull = Sh == Shading::Full;
    constexpr MaterialSet kSet = kFull ? MaterialSet::All : MaterialSet::Seed;
    Color L(0.f), beta(1.f);
    bool specular = true;  // the camera ray sees emitters with weight 1, like a delta bounce
    float prev_pdf = 0.f;
    Vec3 prev_p(0.f);
    const bool lights_on = kMayLight && !scene.lights.empty();
    int diffuse_bounces = 0, specular_bounces = 0;
    // Room for a textured material at the current hit (Full only).
    [[maybe_unused]] std::conditional_t<kFull, MaterialScratch, char> scratch;
    // The ray's cone (for the textures' level of detail): its width at the ray's origin and its
    // spread angle; a non-specular bounce widens the spread.
    const bool footprints = scene.footprints;
    // Alpha, unlit or culled surfaces (intersect_visible), for camera rays and for the others.
    const bool see_through_camera = scene.see_through_camera, see_through = scene.see_through;
    float cone_width = 0.f, cone_spread = pixel_spread;
    for (int depth = 1;; ++depth) {
        Hit hit;
        ++st.rays;
        if (!(kFull && (depth == 1 ? see_through_camera : see_through)
                  ? scene.intersect_visible(ray, hit, depth == 1)
                  : scene.intersect(ray, hit))) {
            // Background: never light-sampled, so every strategy adds it in full.
            const Color bg = scene.background_radiance(ray.d);
            L += beta * bg;
            if (first && !first->albedo_done) {
                first->albedo = first->tint * glm::clamp(bg, Color(0.f), Color(1.f));
                first->albedo_done = true;
            }
            break;
        }
        SurfacePoint sp = scene.surface(hit, ray);
        const Material* shaded = &scene.materials[sp.material];
        if constexpr (kFull) {
            if (footprints) cone_width += cone_spread * hit.t * glm::length(ray.d);
            if (scene.varies(sp)) [[unlikely]] {
                // Textures or vertex colours: the material is built at the hit, its textures
                // filtered over the cone's footprint.
                if (cone_width > 0.f) {
                    const float cos_hit = std::abs(glm::dot(sp.ng, ray.d)) / glm::length(ray.d);
                    sp.footprint = cone_width / std::max(cos_hit, 0.1f);
                }
                shaded = &scene.shading_material(sp, scratch);
            }
        }
        const Material& mat = *shaded;
        Vec3 wo_world = -glm::normalize(ray.d);
        bool front = glm::dot(wo_world, sp.ng) > 0.f;
        const uint8_t mflags = kFull ? scene.flags(sp) : 0;

        // Absorption and unlit emission, which only some materials have, behind one test.
        if constexpr (kFull) {
            if (mflags & (RenderScene::kAbsorbs | RenderScene::kCameraOnly)) [[unlikely]] {
                // Leaving an absorbing volume through its back side: Beer-Lambert over the segment.
                if (!front && (mflags & RenderScene::kAbsorbs)) {
                    const Color sigma = absorption(mat);
                    const float len = hit.t * glm::length(ray.d);
                    beta *= Color(std::exp(-sigma.x * len), std::exp(-sigma.y * len),
                                  std::exp(-sigma.z * len));
                }
                // An unlit surface: its radiance is seen by camera rays only and lights nothing.
                if (depth == 1 && (mflags & RenderScene::kCameraOnly)) {
                    const Emission e = emission(mat);
                    if (front || e.two_sided) L += beta * e.radiance;
                }
            }
        }

        // Emission hit by the previous bounce, MIS-weighted against light sampling.
        if (sp.light >= 0) {
            Color le = emitted<kSet>(mat, front);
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
        } else if (kFull && (mflags & RenderScene::kEmits)) {
            // An emitter that is not a light (never sampled): only this strategy finds it.
            L += beta * emitted<kSet>(mat, front);
        }
        if (first && !first->albedo_done) [[unlikely]]
            record_first_hit<kSet>(*first, mat, sp, ray, hit, front, depth);
        if (depth >= max_depth) break;
        // effects.indirect = false: after one non-specular bounce only that bounce's light counts.
        if (!fx.indirect && diffuse_bounces >= 1) break;

        // Shading frame: the shading normal turned to the side the ray arrives from (decided by
        // the geometric normal); where the viewer is below it (interpolated and geometric normals
        // disagree), the geometric normal is used, so such facets are never black.
        // A shading normal that would reflect the view into the surface is bent toward the
        // geometric one (valid_reflection_normal), as Cycles bends it, for the glTF material.
        const Vec3 ng_side = front ? sp.ng : -sp.ng;
        Vec3 ns_side = front ? sp.ns : -sp.ns;
        if constexpr (kFull) {
            if ((mflags & RenderScene::kBendsNormal) && ns_side != ng_side &&
                glm::dot(ns_side, wo_world) > 0.f)
                ns_side = valid_reflection_normal(ng_side, wo_world, ns_side);
        }
        Frame frame = Frame::from_z(glm::dot(ns_side, wo_world) > 0.f ? ns_side : ng_side);
        Vec3 wo = frame.to_local(wo_world);
        const bool delta = is_delta<kSet>(mat);
        // effects.caustics = false: a path that went diffuse stops at a specular surface.
        if (delta && !fx.caustics && diffuse_bounces > 0) break;
        if (delta && fx.max_specular_depth >= 0 && specular_bounces >= fx.max_specular_depth) break;

        // Sample a light (next event estimation), MIS-weighted against BSDF sampling.
        if constexpr (kMayLight) {
            if (lights_on && !delta) {
                float u_pick = rng.next_float();
                Vec2 u_light(rng.next_float(), rng.next_float());
                LightSample ls;
                Color le;
                // A light below the geometric surface (seen from wo's side) is skipped unless the
                // material transmits, and a light whose side the geometric and the shading
                // normal disagree on is skipped even where the shading normal would let it in.
                Vec3 wi(0.f);
                bool ok = scene.sample_light(sp.p, u_pick, u_light, ls, le) && !is_black(le);
                if constexpr (kFull) {
                    const bool light_above = ok && glm::dot(ls.wi, ng_side) > 0.f;
                    ok = ok && (light_above || (mflags & RenderScene::kTransmits)) &&
                         ((wi = frame.to_local(ls.wi)).z > 0.f) == light_above;
                } else {
                    ok = ok && glm::dot(ls.wi, ng_side) > 0.f;
                    if (ok) wi = frame.to_local(ls.wi);
                }
                if (ok) {
                    // mis weighs by the BSDF's pdf too: with the glTF material, whose lobes
                    // take a set-up, both come from one evaluation (the four simple
                    // materials compute the pdf only for an unoccluded light).
                    constexpr bool kFused = Mode == Integrator::Mis && kFull;
                    [[maybe_unused]] float bsdf_pdf = 0.f;
                    const Color f = kFused ? eval_pdf<kSet>(mat, wo, wi, front, bsdf_pdf)
                                           : eval<kSet>(mat, wo, wi, front);
                    if (!is_black(f)) {
                        ++st.rays;
                        const Ray shadow = spawn_segment(sp.p, sp.err, sp.ng, ls.p, ls.err, ls.n);
                        if (!(kFull && see_through ? scene.occluded_visible(shadow)
                                                   : scene.occluded(shadow))) {
                            float w = 1.f;
                            if constexpr (Mode == Integrator::Mis)
                                w = power_heuristic(
                                    ls.pdf, kFused ? bsdf_pdf : pdf<kSet>(mat, wo, wi, front));
                            L += beta * f * le * (w / ls.pdf);
                        }
                    }
                }
            }
        }

        // Sample the BSDF for the next direction.
        Vec2 u(rng.next_float(), rng.next_float());
        float uc = rng.next_float();
        BsdfSample bs;
        if (!sample<kSet>(mat, wo, front, u, uc, bs)) break;
        const Vec3 wi_world = frame.to_world(bs.wi);
        // A reflection must stay on wo's side of the geometric surface and a refraction must
        // cross it; a direction that disagrees (possible with shading normals) is absorbed.
        if ((bs.wi.z > 0.f) != (glm::dot(wi_world, ng_side) > 0.f)) break;
        beta *= bs.weight;
        if (first && !first->albedo_done) [[unlikely]]
            first->tint = glm::clamp(first->tint * bs.weight, Color(0.f), Color(1.f));
        if (is_black(beta)) break;
        specular = bs.delta;
        if (kFull && !bs.delta) cone_spread = std::max(cone_spread, kRoughConeSpread);
        (bs.delta ? specular_bounces : diffuse_bounces)++;
        prev_pdf = bs.pdf;
        prev_p = sp.p;
        ray = spawn_ray(sp.p, sp.err, sp.ng, wi_world);

        // Russian roulette (unbiased: survivors are reweighted by 1/q). The survival probability
        // is the square root of the throughput's largest component, as Cycles uses: with q =
        // the throughput itself, paths in bright diffuse scenes end so early that the error at
        // equal time is higher.
        if (depth >= kRouletteDepth) {
            float q = std::min(std::sqrt(max_component(beta)), 0.95f);
            if (rng.next_float() >= q) break;
            beta /= q;
        }
    }
    // The path ended on a specular chain (absorbed, or at the depth limit): its tint stands in.
    if (first && !first->albedo_done) first->albedo = first->tint;
    return L;
}

}  // namespace ntraycer
