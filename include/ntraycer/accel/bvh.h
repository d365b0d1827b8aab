#pragma once
/// Bounding volume hierarchy: binned-SAH build (parallel), compact 32-byte nodes, and
/// closest-hit / any-hit traversal in front-to-back order. Geometry-agnostic: boxes go in,
/// the caller's leaf callback tests the primitives.
#include <immintrin.h>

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

/// Children per node of the wide BVH that traversal uses.
inline constexpr int kBvhWidth = 8;

/// A node of the 8-wide BVH that traversal uses: eight child boxes in SoA layout (tested as two
/// SSE halves, or one AVX register), and per child either an inner node index (count 0), a leaf
/// range (count > 0), or nothing (count == kEmpty).
struct alignas(64) BvhWideNode {
    float lo_x[kBvhWidth], lo_y[kBvhWidth], lo_z[kBvhWidth];  ///< child box minima
    float hi_x[kBvhWidth], hi_y[kBvhWidth], hi_z[kBvhWidth];  ///< child box maxima
    uint32_t child[kBvhWidth];  ///< inner node index, or first primitive slot of a leaf
    uint32_t count[kBvhWidth];  ///< 0 inner, > 0 leaf size, kEmpty unused slot
    static constexpr uint32_t kEmpty = 0xFFFFFFFFu;
};
static_assert(sizeof(BvhWideNode) == 256, "BvhWideNode is four cache lines");

/// Build settings.
struct BvhBuildOptions {
    uint32_t max_leaf_size = 8;   ///< a leaf never holds more
    float traversal_cost = 1.0f;  ///< SAH cost of an 8-wide node visit relative to one primitive test
    uint32_t parallel_threshold = 4096;  ///< subtrees larger than this build as parallel tasks
    bool keep_binary = false;            ///< keep the binary tree in Bvh::nodes (tests)

    /// The settings for n primitives. From 65,536 primitives on, a node visit counts as 3
    /// primitive tests: the tree no longer fits in cache, so fewer, fuller nodes pay (1M
    /// triangles: 99 -> 70 bytes per triangle, build 1.5x faster, rendering 5 % faster, bench
    /// 0.55 -> 0.60 of Embree); in smaller scenes 1 renders faster (the Cornell box 20 %, the
    /// 4,003-primitive imported scene 10-20 %; 30k triangles: equal). README, Performance.
    static BvhBuildOptions for_primitives(size_t n) {
        BvhBuildOptions o;
        if (n >= 65536) o.traversal_cost = 3.0f;
        return o;
    }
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

/// The hierarchy: a binned-SAH binary tree is built, then collapsed into an 8-wide tree whose
/// nodes are tested eight boxes at a time; the primitive order the leaves index into.
class Bvh {
public:
    std::vector<BvhWideNode> wide;  ///< 8-wide nodes, root first (what traversal uses)
    std::vector<uint32_t> order;  ///< leaf slot -> primitive index given at build (owners may free it)
    std::vector<BvhNode> nodes;   ///< the binary tree (kept only with keep_binary; else empty)
    size_t binary_nodes = 0;      ///< nodes of the binary tree before collapsing

    /// Builds over the given primitive boxes (any order; index i is primitive i).
    static Bvh build(std::span<const Aabb> boxes, const BvhBuildOptions& opt = {});

    /// Depth of the deepest leaf of the wide tree (root = 1).
    int depth() const;
    /// Bytes of memory used by nodes and order.
    size_t memory_bytes() const {
        return wide.size() * sizeof(BvhWideNode) + nodes.size() * sizeof(BvhNode) + order.size() * 4;
    }

    /// Traversal. `leaf(begin, end, ray)` tests primitives order[begin..end) against ray, shrinks
    /// ray.tmax on a closer hit and returns true if it found one. With AnyHit, traversal stops
    /// at the first leaf reporting a hit. Returns whether anything was hit.
    template <bool AnyHit, typename LeafFn>
    bool traverse(Ray& ray, LeafFn&& leaf) const {
        if (wide.empty()) return false;
        RayBoxData rb(ray);
        // widen = 1 + 2 gamma(3): the far distance is widened so rounding never drops a hit (Ize 2013).
#if defined(__AVX__)
        const __m256 idx8 = _mm256_set1_ps(rb.inv_d.x), idy8 = _mm256_set1_ps(rb.inv_d.y),
                     idz8 = _mm256_set1_ps(rb.inv_d.z);
        const __m256 oix8 = _mm256_set1_ps(rb.o_inv.x), oiy8 = _mm256_set1_ps(rb.o_inv.y),
                     oiz8 = _mm256_set1_ps(rb.o_inv.z);
        const __m256 tmin8 = _mm256_set1_ps(ray.tmin), widen8 = _mm256_set1_ps(1.00000024f);
#else
        const __m128 idx = _mm_set1_ps(rb.inv_d.x), idy = _mm_set1_ps(rb.inv_d.y),
                     idz = _mm_set1_ps(rb.inv_d.z);
        const __m128 oix = _mm_set1_ps(rb.o_inv.x), oiy = _mm_set1_ps(rb.o_inv.y),
                     oiz = _mm_set1_ps(rb.o_inv.z);
        const __m128 tmin = _mm_set1_ps(ray.tmin);
        const __m128 widen = _mm_set1_ps(1.00000024f);
        const __m128i empty = _mm_set1_epi32(-1);
#endif
        struct Entry {
            uint32_t child, count;
            float dist;
        };
        Entry stack[kStackSize];
        int sp = 0;
        bool found = false;
        // The nearest hit child is visited next without going through the stack; the others
        // are pushed farthest first. The visit order is that of pushing all hit children and
        // popping the top (ties: the later child first).
        uint32_t cur = 0;
        for (;;) {
            const BvhWideNode& n = wide[cur];
            alignas(32) float d[kBvhWidth];
            int mask;
#if defined(__AVX__)
            {
                const __m256 tmax8 = _mm256_set1_ps(ray.tmax);
                const __m256 x0 = _mm256_sub_ps(_mm256_mul_ps(_mm256_load_ps(n.lo_x), idx8), oix8);
                const __m256 x1 = _mm256_sub_ps(_mm256_mul_ps(_mm256_load_ps(n.hi_x), idx8), oix8);
                const __m256 y0 = _mm256_sub_ps(_mm256_mul_ps(_mm256_load_ps(n.lo_y), idy8), oiy8);
                const __m256 y1 = _mm256_sub_ps(_mm256_mul_ps(_mm256_load_ps(n.hi_y), idy8), oiy8);
                const __m256 z0 = _mm256_sub_ps(_mm256_mul_ps(_mm256_load_ps(n.lo_z), idz8), oiz8);
                const __m256 z1 = _mm256_sub_ps(_mm256_mul_ps(_mm256_load_ps(n.hi_z), idz8), oiz8);
                const __m256 enter = _mm256_max_ps(_mm256_min_ps(z0, z1),
                                          _mm256_max_ps(_mm256_min_ps(y0, y1),
                                                     _mm256_max_ps(_mm256_min_ps(x0, x1), tmin8)));
                const __m256 exit = _mm256_min_ps(_mm256_max_ps(z0, z1),
                                         _mm256_min_ps(_mm256_max_ps(y0, y1),
                                                    _mm256_min_ps(_mm256_max_ps(x0, x1), tmax8)));
                const __m256 used = _mm256_castsi256_ps(_mm256_xor_si256(
                    _mm256_cmpeq_epi32(_mm256_load_si256(reinterpret_cast<const __m256i*>(n.count)),
                                       _mm256_set1_epi32(-1)),
                    _mm256_set1_epi32(-1)));
                mask = _mm256_movemask_ps(_mm256_and_ps(
                    _mm256_cmp_ps(enter, _mm256_mul_ps(exit, widen8), _CMP_LE_OQ), used));
                _mm256_store_ps(d, enter);
            }
#else
            const __m128 tmax = _mm_set1_ps(ray.tmax);
            mask = 0;
            for (int h = 0; h < kBvhWidth; h += 4) {  // two SSE halves
                // Slabs; min/max operand order keeps a NaN (0 * inf on a slab plane) from
                // spreading: _mm_max_ps / _mm_min_ps return the second operand on NaN.
                __m128 x0 = _mm_sub_ps(_mm_mul_ps(_mm_load_ps(n.lo_x + h), idx), oix);
                __m128 x1 = _mm_sub_ps(_mm_mul_ps(_mm_load_ps(n.hi_x + h), idx), oix);
                __m128 y0 = _mm_sub_ps(_mm_mul_ps(_mm_load_ps(n.lo_y + h), idy), oiy);
                __m128 y1 = _mm_sub_ps(_mm_mul_ps(_mm_load_ps(n.hi_y + h), idy), oiy);
                __m128 z0 = _mm_sub_ps(_mm_mul_ps(_mm_load_ps(n.lo_z + h), idz), oiz);
                __m128 z1 = _mm_sub_ps(_mm_mul_ps(_mm_load_ps(n.hi_z + h), idz), oiz);
                __m128 enter = _mm_max_ps(_mm_min_ps(z0, z1),
                                          _mm_max_ps(_mm_min_ps(y0, y1),
                                                     _mm_max_ps(_mm_min_ps(x0, x1), tmin)));
                __m128 exit = _mm_min_ps(_mm_max_ps(z0, z1),
                                         _mm_min_ps(_mm_max_ps(y0, y1),
                                                    _mm_min_ps(_mm_max_ps(x0, x1), tmax)));
                const __m128i counts =
                    _mm_load_si128(reinterpret_cast<const __m128i*>(n.count + h));
                const __m128 used = _mm_castsi128_ps(
                    _mm_xor_si128(_mm_cmpeq_epi32(counts, empty), empty));
                mask |= _mm_movemask_ps(_mm_and_ps(_mm_cmple_ps(enter, _mm_mul_ps(exit, widen)),
                                                   used))
                        << h;
                _mm_store_ps(d + h, enter);
            }
#endif
            Entry next;
            if (mask) {
                Entry hits[kBvhWidth];
                int k = 0;
                for (int m = mask; m; m &= m - 1) {
                    const int c = __builtin_ctz(unsigned(m));
                    hits[k++] = {n.child[c], n.count[c], d[c]};
                }
                if constexpr (!AnyHit)  // any-hit rays take the children in any order
                    for (int a = 1; a < k; ++a)  // insertion sort, descending distance (stable)
                        for (int b = a; b > 0 && hits[b].dist > hits[b - 1].dist; --b)
                            std::swap(hits[b], hits[b - 1]);
                for (int c = 0; c + 1 < k; ++c) {
                    // Start loading the inner children now: traversal waits on memory (perf).
                    if (hits[c].count == 0) {
                        const char* p = reinterpret_cast<const char*>(&wide[hits[c].child]);
                        _mm_prefetch(p, _MM_HINT_T0);
                        _mm_prefetch(p + 64, _MM_HINT_T0);
                        _mm_prefetch(p + 128, _MM_HINT_T0);
                        _mm_prefetch(p + 192, _MM_HINT_T0);
                    }
                    stack[sp++] = hits[c];
                }
                next = hits[k - 1];
            } else {
                next.count = BvhWideNode::kEmpty;  // nothing hit here: pop
            }
            // Leaves are tested as they come; the loop continues at the next inner node.
            for (;;) {
                if (next.count == 0) break;
                if (next.count != BvhWideNode::kEmpty) {
                    if (leaf(next.child, next.child + next.count, ray)) {
                        found = true;
                        if constexpr (AnyHit) return true;
                    }
                }
                do {
                    if (sp == 0) return found;
                    next = stack[--sp];
                } while (next.dist > ray.tmax);  // farther than the closest hit so far
            }
            cur = next.child;
        }
        return found;
    }

    /// Traversal stack: at most kBvhWidth - 1 entries per wide level + 1 (the build keeps the
    /// binary depth, and so the wide depth, below 128).
    static constexpr int kStackSize = (kBvhWidth - 1) * 128 + 1;
    static constexpr int kMaxSahDepth = 64;  ///< below this depth splits are median splits
};

}  // namespace ntraycer
