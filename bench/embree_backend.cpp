#include "embree_backend.h"

#include <cstdlib>

#include <embree3/rtcore.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace ntbench {

struct EmbreeTracer::Impl {
    RTCDevice device = nullptr;
    RTCScene scene = nullptr;
    double build_ms = 0;
    std::atomic<long long> bytes{0}, peak{0};
    static bool monitor(void* user, ssize_t delta, bool) {
        auto* self = static_cast<Impl*>(user);
        long long now = self->bytes.fetch_add(delta) + delta;
        long long p = self->peak.load();
        while (now > p && !self->peak.compare_exchange_weak(p, now)) {
        }
        return true;
    }
};

EmbreeTracer::EmbreeTracer(const Mesh& mesh, int threads, const std::string& quality)
    : impl_(std::make_unique<Impl>()) {
    std::string cfg = "threads=" + std::to_string(threads);
    // More device settings from the environment, e.g. NT_EMBREE_CONFIG=isa=avx2 to compare at the
    // instruction set our traversal uses (Embree picks AVX-512 where the CPU has it).
    if (const char* extra = std::getenv("NT_EMBREE_CONFIG"); extra && *extra) cfg += std::string(",") + extra;
    impl_->device = rtcNewDevice(cfg.c_str());
    if (!impl_->device) throw std::runtime_error("Embree: rtcNewDevice failed");
    rtcSetDeviceMemoryMonitorFunction(impl_->device, &Impl::monitor, impl_.get());
    auto t0 = std::chrono::steady_clock::now();
    impl_->scene = rtcNewScene(impl_->device);
    RTCBuildQuality q = quality == "high"  ? RTC_BUILD_QUALITY_HIGH
                        : quality == "low" ? RTC_BUILD_QUALITY_LOW
                                           : RTC_BUILD_QUALITY_MEDIUM;
    rtcSetSceneBuildQuality(impl_->scene, q);
    // NT_EMBREE_ROBUST=1 builds the scene with RTC_SCENE_FLAG_ROBUST: Embree's robust node test
    // and watertight triangle test, the guarantees our traversal gives (like for like).
    if (const char* rb = std::getenv("NT_EMBREE_ROBUST"); rb && std::string(rb) == "1")
        rtcSetSceneFlags(impl_->scene, RTC_SCENE_FLAG_ROBUST);
    RTCGeometry g = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
    rtcSetGeometryBuildQuality(g, q);
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0,
                                                          RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                                          mesh.positions.size()));
    for (size_t i = 0; i < mesh.positions.size(); ++i)
        for (int c = 0; c < 3; ++c) v[3 * i + c] = mesh.positions[i][c];
    auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
        g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), mesh.triangles.size()));
    for (size_t i = 0; i < mesh.triangles.size(); ++i)
        for (int c = 0; c < 3; ++c) idx[3 * i + c] = mesh.triangles[i][c];
    rtcCommitGeometry(g);
    rtcAttachGeometry(impl_->scene, g);
    rtcReleaseGeometry(g);
    rtcCommitScene(impl_->scene);
    impl_->build_ms =
        1e3 * std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (rtcGetDeviceError(impl_->device) != RTC_ERROR_NONE)
        throw std::runtime_error("Embree: scene build failed");
}

EmbreeTracer::~EmbreeTracer() {
    if (impl_->scene) rtcReleaseScene(impl_->scene);
    if (impl_->device) rtcReleaseDevice(impl_->device);
}

double EmbreeTracer::build_ms() const { return impl_->build_ms; }
double EmbreeTracer::memory_bytes() const { return double(impl_->peak.load()); }

void EmbreeTracer::closest(const RayRec& r, HitRec& out) const {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRayHit rh{};
    rh.ray.org_x = r.o[0];
    rh.ray.org_y = r.o[1];
    rh.ray.org_z = r.o[2];
    rh.ray.dir_x = r.d[0];
    rh.ray.dir_y = r.d[1];
    rh.ray.dir_z = r.d[2];
    rh.ray.tnear = r.tnear;
    rh.ray.tfar = r.tfar;
    rh.ray.mask = ~0u;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(impl_->scene, &ctx, &rh);
    bool hit = rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
    out.flags = (out.flags & ~1u) | (hit ? 1u : 0u);
    out.t = hit ? rh.ray.tfar : std::numeric_limits<float>::infinity();
    out.prim = hit ? rh.hit.primID : 0xFFFFFFFFu;
}

void EmbreeTracer::any(const RayRec& r, HitRec& out) const {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRay ray{};
    ray.org_x = r.o[0];
    ray.org_y = r.o[1];
    ray.org_z = r.o[2];
    ray.dir_x = r.d[0];
    ray.dir_y = r.d[1];
    ray.dir_z = r.d[2];
    ray.tnear = r.tnear;
    ray.tfar = r.tfar;
    ray.mask = ~0u;
    rtcOccluded1(impl_->scene, &ctx, &ray);
    bool occ = ray.tfar < 0.f;  // Embree sets tfar = -inf when occluded
    out.flags = (out.flags & ~2u) | (occ ? 2u : 0u);
}

}  // namespace ntbench
