#pragma once
/// Ray and axis-aligned bounding box.
#include "ntraycer/core/math.h"

namespace ntraycer {

/// A ray o + t*d for t in [tmin, tmax]; d need not be unit length.
struct Ray {
    Vec3 o;                  ///< origin
    Vec3 d;                  ///< direction
    float tmin = 0.f;        ///< start of the valid interval
    float tmax = kInfinity;  ///< end of the valid interval
    /// Point at parameter t.
    Vec3 at(float t) const { return o + t * d; }
};

/// Axis-aligned bounding box; empty when lo > hi.
struct Aabb {
    Vec3 lo{kInfinity};   ///< minimum corner
    Vec3 hi{-kInfinity};  ///< maximum corner
    /// Grows the box to contain p.
    void extend(const Vec3& p) {
        lo = glm::min(lo, p);
        hi = glm::max(hi, p);
    }
    /// Grows the box to contain b.
    void extend(const Aabb& b) {
        lo = glm::min(lo, b.lo);
        hi = glm::max(hi, b.hi);
    }
    /// Extent along each axis.
    Vec3 diagonal() const { return hi - lo; }
    /// Centre of the box.
    Vec3 center() const { return 0.5f * (lo + hi); }
    /// Half the surface area (enough for SAH ratios); 0 for an empty box.
    float half_area() const {
        Vec3 e = glm::max(hi - lo, Vec3(0.f));
        return e.x * e.y + e.y * e.z + e.z * e.x;
    }
    /// Axis of largest extent.
    int largest_axis() const {
        Vec3 e = diagonal();
        return (e.x >= e.y && e.x >= e.z) ? 0 : (e.y >= e.z ? 1 : 2);
    }
    /// True when the box contains no point.
    bool empty() const { return lo.x > hi.x || lo.y > hi.y || lo.z > hi.z; }
};

}  // namespace ntraycer
