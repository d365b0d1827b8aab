#pragma once
// Optional reference tracer for ntraycer_bench: Intel Embree 3 (Debian's libembree-dev), compiled
// only when CMake finds it. Not a dependency of the renderer.
#include <memory>
#include <string>
#include <vector>

#include "ntformats.h"
#include "ntraycer/accel/bvh.h"

namespace ntbench {

/// An Embree scene of one triangle mesh.
class EmbreeTracer {
public:
    /// Builds with the given quality ("low", "medium", "high") on `threads` threads; records the
    /// build time and the bytes Embree allocated (device memory monitor). With `robust` (or
    /// NT_EMBREE_ROBUST=1 in the environment) the scene gets RTC_SCENE_FLAG_ROBUST.
    EmbreeTracer(const Mesh& mesh, int threads, const std::string& quality, bool robust = false);
    ~EmbreeTracer();
    EmbreeTracer(const EmbreeTracer&) = delete;
    EmbreeTracer& operator=(const EmbreeTracer&) = delete;
    double build_ms() const;      ///< rtcCommitScene time
    double memory_bytes() const;  ///< peak bytes Embree allocated (BVH and its copies of data)
    /// rtcIntersect1: fills flags bit 0, t and prim.
    void closest(const RayRec& r, HitRec& out) const;
    /// rtcOccluded1: fills flags bit 1.
    void any(const RayRec& r, HitRec& out) const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

/// Our 8-wide tree, built by Embree's SAH builder (rtcBuildBVH, MEDIUM quality, 8 children per
/// node, leaves of up to max_leaf primitives costed in groups of `block`): for tracing the same
/// rays with our traversal over Embree's tree (ntraycer_bench --embree-tree).
ntraycer::Bvh embree_built_bvh(const std::vector<ntraycer::Aabb>& boxes, int threads,
                               unsigned block, unsigned max_leaf, float trav_cost, float int_cost);
}  // namespace ntbench
