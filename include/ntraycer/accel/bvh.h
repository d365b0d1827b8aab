#pragma once
/// Bounding volume hierarchy: binned-SAH build (parallel), compact 32-byte nodes, and
/// closest-hit / any-hit traversal in front-to-back order. Geometry-agnostic: boxes go in,
/// the caller's leaf callback tests the primitives.
#include <cstdint>
#include <span>
#include <vector>

#include "ntraycer/core/ray.h"

namespace ntraycer {

/// One BVH node. Inner node: count == 0 and children are nodes first and first+1.
/// Leaf: primitives order[first .. first+count).
struct BvhNode {
    Vec3 lo;         ///< box minimum
    uint32_t first;  ///< left child index (inner) or first primitive slot (leaf)
    Vec3 hi;         ///< box maximum
    uint32_t count;  ///< number of primitives (leaf), 0 for inner nodes
};
static_assert(sizeof(BvhNode) == 32, "BvhNode must stay compact");

/// Build settings.
struct BvhBuildOptions {
    uint32_t max_leaf_size = 8;   ///< a leaf never holds more
    float traversal_cost = 1.0f;  ///< SAH cost of an inner node relative to one primitive test
    uint32_t parallel_threshold = 4096;  ///< subtrees larger than this build as parallel tasks
};

/// Precomputed per-ray data for box tests.
struct RayBoxData {
    Vec3 inv_d;  ///< 1 / direction (inf for zero components)
    Vec3 o_inv;  ///< origin * inv_d, so each slab distance is one multiply-subtract
    explicit RayBoxData(const Ray& r)
        : inv_d(1.f / r.d.x, 1.f / r.d.y, 1.f / r.d.z), o_inv(r.o * inv_d) {}
};

/// Entry distance of the ray into node n within [tmin, tmax], or +inf on a miss. The far
/// distance is widened by 2 gamma(3) so rounding never drops a hit (Ize 2013).
[[gnu::always_inline]] inline float intersect_node(const BvhNode& n, const RayBoxData& r,
                                                   float tmin, float tmax) {
    Vec3 t0 = n.lo * r.inv_d - r.o_inv;
    Vec3 t1 = n.hi * r.inv_d - r.o_inv;
    Vec3 tn = glm::min(t0, t1), tf = glm::max(t0, t1);
    // max/min written so a NaN (0 * inf on a slab plane) leaves the bound unchanged.
    float enter = std::max(std::max(std::max(tmin, tn.x), tn.y), tn.z);
    float exit = std::min(std::min(std::min(tmax, tf.x), tf.y), tf.z) * 1.00000024f;
    return enter <= exit ? enter : kInfinity;
}

/// The hierarchy: nodes (root at 0) and the primitive order the leaves index into.
class Bvh {
public:
    std::vector<BvhNode> nodes;   ///< node array, root first
    std::vector<uint32_t> order;  ///< leaf slot -> primitive index given at build

    /// Builds over the given primitive boxes (any order; index i is primitive i).
    static Bvh build(std::span<const Aabb> boxes, const BvhBuildOptions& opt = {});

    /// Depth of the deepest leaf (root = 1).
    int depth() const;
    /// Bytes of memory used by nodes and order.
    size_t memory_bytes() const { return nodes.size() * sizeof(BvhNode) + order.size() * 4; }

    /// Traversal. `leaf(begin, end, ray)` tests primitives order[begin..end) against ray, shrinks
    /// ray.tmax on a closer hit and returns true if it found one. With AnyHit, traversal stops
    /// at the first leaf reporting a hit. Returns whether anything was hit.
    template <bool AnyHit, typename LeafFn>
    bool traverse(Ray& ray, LeafFn&& leaf) const {
        if (nodes.empty() || order.empty()) return false;
        RayBoxData rb(ray);
        uint32_t stack[kStackSize];
        int sp = 0;
        bool found = false;
        uint32_t cur = 0;
        if (intersect_node(nodes[0], rb, ray.tmin, ray.tmax) == kInfinity) return false;
        for (;;) {
            const BvhNode& n = nodes[cur];
            if (n.count > 0) {
                if (leaf(n.first, n.first + n.count, ray)) {
                    found = true;
                    if constexpr (AnyHit) return true;
                }
            } else {
                uint32_t l = n.first, r = n.first + 1;
                float tl = intersect_node(nodes[l], rb, ray.tmin, ray.tmax);
                float tr = intersect_node(nodes[r], rb, ray.tmin, ray.tmax);
                if (tl != kInfinity && tr != kInfinity) {
                    if (tr < tl) std::swap(l, r);
                    stack[sp++] = r;  // far child later
                    cur = l;
                    continue;
                }
                if (tl != kInfinity) {
                    cur = l;
                    continue;
                }
                if (tr != kInfinity) {
                    cur = r;
                    continue;
                }
            }
            // Pop, skipping nodes now farther than the closest hit.
            for (;;) {
                if (sp == 0) return found;
                cur = stack[--sp];
                if (!found || intersect_node(nodes[cur], rb, ray.tmin, ray.tmax) != kInfinity)
                    break;
            }
        }
    }

    static constexpr int kStackSize = 128;   ///< traversal stack; build keeps depth below it
    static constexpr int kMaxSahDepth = 64;  ///< below this depth splits are median splits
};

}  // namespace ntraycer
