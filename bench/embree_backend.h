#pragma once
// Optional reference tracer for ntraycer_bench: Intel Embree 3 (Debian's libembree-dev), compiled
// only when CMake finds it. Not a dependency of the renderer.
#include <memory>
#include <string>

#include "ntformats.h"

namespace ntbench {

/// An Embree scene of one triangle mesh.
class EmbreeTracer {
public:
    /// Builds with the given quality ("low", "medium", "high") on `threads` threads; records the
    /// build time and the bytes Embree allocated (device memory monitor).
    EmbreeTracer(const Mesh& mesh, int threads, const std::string& quality);
    ~EmbreeTracer();
    EmbreeTracer(const EmbreeTracer&) = delete;
    EmbreeTracer& operator=(const EmbreeTracer&) = delete;
    double build_ms() const;       ///< rtcCommitScene time
    double memory_bytes() const;   ///< peak bytes Embree allocated (BVH and its copies of data)
    /// rtcIntersect1: fills flags bit 0, t and prim.
    void closest(const RayRec& r, HitRec& out) const;
    /// rtcOccluded1: fills flags bit 1.
    void any(const RayRec& r, HitRec& out) const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace ntbench
