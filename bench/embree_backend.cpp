#include "embree_backend.h"

#include <embree3/rtcore.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "ntraycer/accel/bvh.h"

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

EmbreeTracer::EmbreeTracer(const Mesh& mesh, int threads, const std::string& quality, bool robust)
    : impl_(std::make_unique<Impl>()) {
    std::string cfg = "threads=" + std::to_string(threads);
    // More device settings from the environment, e.g. NT_EMBREE_CONFIG=isa=avx2 to compare at the
    // instruction set our traversal uses (Embree picks AVX-512 where the CPU has it).
    if (const char* extra = std::getenv("NT_EMBREE_CONFIG"); extra && *extra)
        cfg += std::string(",") + extra;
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
    if (const char* rb = std::getenv("NT_EMBREE_ROBUST"); robust || (rb && std::string(rb) == "1"))
        rtcSetSceneFlags(impl_->scene, RTC_SCENE_FLAG_ROBUST);
    RTCGeometry g = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
    rtcSetGeometryBuildQuality(g, q);
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(
        g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), mesh.positions.size()));
    for (size_t i = 0; i < mesh.positions.size(); ++i)
        for (int c = 0; c < 3; ++c) v[3 * i + c] = mesh.positions[i][c];
    auto* idx = static_cast<unsigned*>(
        rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned),
                                mesh.triangles.size()));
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

// Our traversal over a tree from Embree's builder (--embree-tree): whether the gap to Embree is
// in the tree or in the traversal. rtcBuildBVH runs the SAH builder Embree uses for its own
// scenes (its BVHBuilderBinnedSAH); the callbacks build a pointer tree, converted below into our
// 8-wide nodes, breadth first, with the leaves' primitives in `order`.
namespace ntbench {
namespace {
struct EHead {
    bool leaf;
    unsigned n;  // children, or primitives of a leaf
};
struct ENode {
    EHead h;
    void* child[8];
    RTCBounds b[8];
};
// A leaf: an EHead with leaf = true, followed by its h.n primitive ids.
inline uint32_t* leaf_ids(EHead* h) { return reinterpret_cast<uint32_t*>(h + 1); }
}  // namespace

ntraycer::Bvh embree_built_bvh(const std::vector<ntraycer::Aabb>& boxes, int threads,
                               unsigned block, unsigned max_leaf, float trav_cost, float int_cost) {
    RTCDevice dev = rtcNewDevice(("threads=" + std::to_string(threads)).c_str());
    if (!dev) throw std::runtime_error("Embree: rtcNewDevice failed");
    RTCBVH ebvh = rtcNewBVH(dev);
    std::vector<RTCBuildPrimitive> prims(boxes.size());
    for (size_t i = 0; i < boxes.size(); ++i) {
        RTCBuildPrimitive& p = prims[i];
        p.lower_x = boxes[i].lo.x, p.lower_y = boxes[i].lo.y, p.lower_z = boxes[i].lo.z;
        p.upper_x = boxes[i].hi.x, p.upper_y = boxes[i].hi.y, p.upper_z = boxes[i].hi.z;
        p.geomID = 0;
        p.primID = unsigned(i);
    }
    RTCBuildArguments a = rtcDefaultBuildArguments();
    a.buildQuality = RTC_BUILD_QUALITY_MEDIUM;
    a.maxBranchingFactor = 8;
    a.maxDepth = 64;
    a.sahBlockSize = block;
    a.minLeafSize = 1;
    a.maxLeafSize = max_leaf;
    a.traversalCost = trav_cost;
    a.intersectionCost = int_cost;
    a.bvh = ebvh;
    a.primitives = prims.data();
    a.primitiveCount = prims.size();
    a.primitiveArrayCapacity = prims.size();
    a.createNode = [](RTCThreadLocalAllocator al, unsigned, void*) -> void* {
        auto* n = static_cast<ENode*>(rtcThreadLocalAlloc(al, sizeof(ENode), 16));
        n->h = {false, 0};
        return n;
    };
    a.setNodeChildren = [](void* np, void** ch, unsigned cnt, void*) {
        auto* n = static_cast<ENode*>(np);
        n->h.n = cnt;
        for (unsigned i = 0; i < cnt; ++i) n->child[i] = ch[i];
    };
    a.setNodeBounds = [](void* np, const RTCBounds** b, unsigned cnt, void*) {
        auto* n = static_cast<ENode*>(np);
        for (unsigned i = 0; i < cnt; ++i) n->b[i] = *b[i];
    };
    a.createLeaf = [](RTCThreadLocalAllocator al, const RTCBuildPrimitive* p, size_t cnt,
                      void*) -> void* {
        auto* l = static_cast<EHead*>(rtcThreadLocalAlloc(al, sizeof(EHead) + 4 * cnt, 16));
        *l = {true, unsigned(cnt)};
        for (size_t i = 0; i < cnt; ++i) leaf_ids(l)[i] = p[i].primID;
        return l;
    };
    const auto* root = static_cast<const EHead*>(rtcBuildBVH(&a));
    if (!root || root->leaf || rtcGetDeviceError(dev) != RTC_ERROR_NONE) {
        rtcReleaseBVH(ebvh);
        rtcReleaseDevice(dev);
        throw std::runtime_error("Embree: rtcBuildBVH gave no inner root");
    }
    ntraycer::Bvh out;
    std::vector<const ENode*> queue{reinterpret_cast<const ENode*>(root)};  // index = wide node
    for (size_t q = 0; q < queue.size(); ++q) {
        const ENode* n = queue[q];
        ntraycer::BvhWideNode w;
        for (int c = int(n->h.n); c < ntraycer::kBvhWidth; ++c) w.set_empty(c);
        for (int c = 0; c < int(n->h.n); ++c) {
            const RTCBounds& b = n->b[c];
            const ntraycer::Vec3 lo(b.lower_x, b.lower_y, b.lower_z),
                hi(b.upper_x, b.upper_y, b.upper_z);
            auto* head = static_cast<EHead*>(n->child[c]);
            if (head->leaf) {
                w.set_slot(c, lo, hi, uint32_t(out.order.size()), head->n);
                out.order.insert(out.order.end(), leaf_ids(head), leaf_ids(head) + head->n);
            } else {
                w.set_slot(c, lo, hi, uint32_t(queue.size()), 0);
                queue.push_back(reinterpret_cast<const ENode*>(head));
            }
        }
        out.wide.push_back(w);
    }
    rtcReleaseBVH(ebvh);
    rtcReleaseDevice(dev);
    return out;
}
}  // namespace ntbench
