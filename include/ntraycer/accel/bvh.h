#pragma once
/// Bounding volume hierarchy: binned-SAH binary build (parallel), SAH-optimal collapse into
/// 8-wide nodes, and closest-hit / any-hit traversal in front-to-back order. Geometry-agnostic:
/// boxes go in, the caller's leaf callback tests the primitives.
#include <immintrin.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <span>
#include <string_view>
#include <type_traits>
#include <vector>

#include "ntraycer/core/inline.h"
#include "ntraycer/core/ray.h"
#include "ntraycer/core/simd.h"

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
/// range (count > 0), or nothing (count == kEmpty, with all six planes at +inf: a box behind
/// every ray that has a negative direction component, and at entry and exit distance +inf for
/// the others, which the box test's far limit kBoxFar rejects; so no mask of used slots is
/// needed, and a slot that is hit anyway, by a degenerate direction, is skipped by its count).
struct alignas(64) BvhWideNode {
    float lo_x[kBvhWidth], lo_y[kBvhWidth], lo_z[kBvhWidth];  ///< child box minima
    float hi_x[kBvhWidth], hi_y[kBvhWidth], hi_z[kBvhWidth];  ///< child box maxima
    uint32_t child[kBvhWidth];  ///< inner node index, or first primitive slot of a leaf
    uint32_t count[kBvhWidth];  ///< 0 inner, > 0 leaf size, kEmpty unused slot
    static constexpr uint32_t kEmpty = 0xFFFFFFFFu;

    /// Slot c: the box lo..hi, and an inner node index (count 0) or a leaf's first slot.
    void set_slot(int c, const Vec3& lo, const Vec3& hi, uint32_t child_, uint32_t count_) {
        lo_x[c] = lo.x, lo_y[c] = lo.y, lo_z[c] = lo.z;
        hi_x[c] = hi.x, hi_y[c] = hi.y, hi_z[c] = hi.z;
        child[c] = child_;
        count[c] = count_;
    }
    /// Slot c unused: every plane at +inf, count kEmpty.
    void set_empty(int c) { set_slot(c, Vec3(kInfinity), Vec3(kInfinity), 0, kEmpty); }
};
static_assert(sizeof(BvhWideNode) == 256, "BvhWideNode is four cache lines");

/// A leaf of the wide tree: child slot c of node `node`, primitives order[first .. first+count).
struct BvhLeafRef {
    uint32_t node, c, first, count;
};

/// Build settings.
struct BvhBuildOptions {
    uint32_t max_leaf_size = 8;   ///< a leaf never holds more
    float traversal_cost = 1.0f;  ///< SAH cost of an 8-wide node visit relative to one leaf test
                                  ///< (of cost_block primitives)
    uint32_t parallel_threshold = 4096;  ///< subtrees larger than this build as parallel tasks
    /// Nodes of at least this many primitives are binned in parallel, with the same bins, so the
    /// same tree: the top of the tree, which one thread would otherwise bin while the others wait.
    uint32_t parallel_binning = 65536;
    bool keep_binary = false;  ///< keep the binary tree in Bvh::nodes (tests)
    uint32_t cost_block = 1;   ///< primitives tested together: a leaf costs ceil(n / cost_block)
    /// The binary build splits every node it can down to single primitives and the collapse
    /// chooses the leaves (a subtree of up to max_leaf_size primitives becomes one where that is
    /// cheaper than a wide node), instead of the binary build's SAH deciding them: a split into
    /// a wide node's free slots costs no node visit, which the binary SAH charges.
    bool collapse_leaves = false;

    /// SAH cost of a leaf of n primitives: its number of leaf-test groups, ceil(n / cost_block).
    float leaf_cost(uint32_t n) const { return float((n + cost_block - 1) / cost_block); }

    /// The settings for n primitives. From 65,536 primitives on, leaves are costed in groups of
    /// eight (the AVX2 traversal tests up to eight triangles, two blocks, at once), a node visit
    /// as one group test: such a tree no longer fits in cache, so fewer, fuller nodes pay, and
    /// it takes less memory. In smaller scenes one node visit costs one primitive test. Which is
    /// faster depends on how many rays escape (tools/leaf_group_scenes.py measures both); the
    /// environment variable NTRAYCER_BVH_LEAF_GROUP (1 to 64) overrides the group size for every
    /// n, to measure one against the other (docs/performance-log.md has the figures).
    static BvhBuildOptions for_primitives(size_t n) {
        BvhBuildOptions o;
        if (n >= 65536) o.cost_block = 8;
        if (const uint32_t g = leaf_group_override()) o.cost_block = g;
        return o;
    }

    /// NTRAYCER_BVH_LEAF_GROUP as a group size, 0 when it is unset (or not a whole number from 1
    /// to 64, which is ignored). Read at each call: a build is rare.
    static uint32_t leaf_group_override() {
        const char* v = std::getenv("NTRAYCER_BVH_LEAF_GROUP");
        if (!v || !*v) return 0;
        char* end = nullptr;
        const long g = std::strtol(v, &end, 10);
        return (*end == '\0' && g >= 1 && g <= 64) ? uint32_t(g) : 0;
    }
};

/// Far-distance widening of the box tests: 1 + 2 gamma(3), rounded up to the next float but one
/// (so the widening's own rounding cannot undo it). Each slab distance (plane - o) * (1 / d)
/// takes three roundings, so it is within gamma(3) of the exact distance, and a box the ray
/// meets is never missed (Ize 2013, "Robust BVH Ray Traversal"; pbrt's Bounds3::IntersectP).
inline constexpr float kBoxWiden = 1.f + 4.f * 0x1p-23f;

/// The farthest exit distance a box test accepts, 2^127 (boxes beyond it are missed): an unused
/// slot (all planes at +inf) has entry and exit +inf for a ray whose direction components are
/// all positive, which a far limit of +inf would accept (and then skip by the slot's count,
/// after pushing it or counting it among the hit children). 2^127 x kBoxWiden is finite, so
/// +inf stays above it.
inline constexpr float kBoxFar = 0x1p127f;

/// Precomputed per-ray data for box tests. The slab distance (plane - o) * (1 / d) is computed
/// as (o - plane) * neg_inv_d, the same bits (negation is exact), so the plane can be the
/// subtraction's memory operand.
///
/// A zero direction component (+0 or -0: the same ray), or a denormal one whose -1 / d
/// overflows, gets neg_inv_d = +inf whatever its sign. Its slab distances are then -inf or +inf,
/// or NaN (0 * inf) on a plane through the origin, and the box test's operand order makes such
/// a NaN leave its bound unchanged: the entry side takes min(t0, t1), the exit side max(t1, t0),
/// each returning its second operand on a NaN (SSE's min / max): the other plane's infinity,
/// which is the unconstrained side there, or the NaN itself, which the next min / max ignores as
/// its first operand. So a ray running in a box's face plane meets the box. (With -inf for +0,
/// or the exit side taking max(t0, t1), the box whose lo plane held the origin was lost:
/// test_accel.cpp.)
struct RayBoxData {
    Vec3 o;  ///< origin
    /// -1 / direction in lanes 0-2, the negated 1 / d (+inf for a zero component); lane 3 unused
    alignas(16) float neg_inv_d[4];
    /// The three divisions as one SSE division, the scalar bits per lane (IEEE): three scalar
    /// divisions in a row would wait on the divider in turn.
    explicit RayBoxData(const Ray& r) : o(r.o) {
        const __m128 n = _mm_div_ps(_mm_set1_ps(-1.f), _mm_setr_ps(r.d.x, r.d.y, r.d.z, 1.f));
        // An infinite quotient (+-inf) loses its sign bit: +inf.
        const __m128 sign = _mm_set1_ps(-0.f);
        const __m128 inf = _mm_cmpeq_ps(_mm_andnot_ps(sign, n), _mm_set1_ps(kInfinity));
        _mm_store_ps(neg_inv_d, _mm_andnot_ps(_mm_and_ps(inf, sign), n));
    }
};

/// The hierarchy: a binned-SAH binary tree is built, then collapsed into an 8-wide tree whose
/// nodes are tested eight boxes at a time; the primitive order the leaves index into.
class Bvh {
public:
    std::vector<BvhWideNode> wide;  ///< 8-wide nodes, root first (what traversal uses)
    std::vector<uint32_t>
        order;  ///< leaf slot -> primitive index given at build (owners may free it)
    std::vector<BvhNode> nodes;  ///< the binary tree (kept only with keep_binary; else empty)
    size_t binary_nodes = 0;     ///< nodes of the binary tree before collapsing

    /// Builds over the given primitive boxes (any order; index i is primitive i).
    static Bvh build(std::span<const Aabb> boxes, const BvhBuildOptions& opt = {});

    /// Depth of the deepest leaf of the wide tree (root = 1).
    int depth() const;
    /// Every leaf of the wide tree, in slot order.
    std::vector<BvhLeafRef> leaves() const;
    /// Renumbers a leaf: traversal passes [first, first + count) to the leaf callback, whose
    /// meaning is the owner's (RenderScene names a leaf of triangles by its first triangle slot).
    void set_leaf_first(const BvhLeafRef& leaf, uint32_t first) {
        wide[leaf.node].child[leaf.c] = first;
    }
    /// Bytes of memory used by nodes and order.
    size_t memory_bytes() const {
        return wide.size() * sizeof(BvhWideNode) + nodes.size() * sizeof(BvhNode) +
               order.size() * 4;
    }

    /// Traversal. `leaf(begin, end, ray)` tests primitives order[begin..end) against ray, shrinks
    /// ray.tmax on a closer hit and returns true if it found one. With AnyHit, traversal stops
    /// at the first leaf reporting a hit. Returns whether anything was hit. A callback that
    /// takes an instruction-set tag first, `leaf(isa, begin, end, ray)`, is passed SimdSse or
    /// SimdAvx2: the one traversal runs in (the AVX2 traversal is flattened, so what the
    /// callback calls for AVX2 is inlined into it).
    template <bool AnyHit, typename LeafFn>
    bool traverse(Ray& ray, LeafFn&& leaf) const {
        if (simd_avx2()) return traverse_avx2<AnyHit>(ray, leaf);
        return traverse_sse<AnyHit>(ray, leaf);
    }

    /// True when traversal runs its AVX2 variant: the CPU has AVX2 and the environment variable
    /// NTRAYCER_SIMD is not "sse" (read once; for measuring one against the other).
    static bool simd_avx2() {
        static const bool on = [] {
            const char* v = std::getenv("NTRAYCER_SIMD");
            return __builtin_cpu_supports("avx2") && !(v && std::string_view(v) == "sse");
        }();
        return on;
    }

    /// The traversal for the baseline instruction set (public for the test that compares the
    /// two ray by ray). Never inlined: inlined into the flattened AVX2 render kernel
    /// (renderer.cpp), it doubled that file's compile time.
    template <bool AnyHit, typename LeafFn>
    [[gnu::noinline]] bool traverse_sse(Ray& ray, LeafFn&& leaf) const {
        return traverse_body<SimdSse, AnyHit>(ray, leaf);
    }
    /// The traversal compiled for AVX2, with everything it calls inlined into it (gnu::flatten):
    /// the box test and the leaf callback become AVX2 code.
    template <bool AnyHit, typename LeafFn>
    [[gnu::noinline, gnu::flatten]] NT_TARGET_AVX2 bool traverse_avx2(Ray& ray,
                                                                      LeafFn&& leaf) const {
        return traverse_body<SimdAvx2, AnyHit>(ray, leaf);
    }

    /// Calls leaf(Isa{}, b, e, r) when the callback takes an instruction-set tag, else leaf(b, e,
    /// r).
    template <typename Isa, typename LeafFn>
    NT_ALWAYS_INLINE static bool call_leaf(LeafFn& leaf, uint32_t b, uint32_t e, Ray& r) {
        if constexpr (std::is_invocable_v<LeafFn&, Isa, uint32_t, uint32_t, Ray&>)
            return leaf(Isa{}, b, e, r);
        else
            return leaf(b, e, r);
    }

    /// Traversal stack: at most kBvhWidth - 1 entries per wide level + 1 (the build keeps the
    /// binary depth, and so the wide depth, below 128).
    static constexpr int kStackSize = (kBvhWidth - 1) * 128 + 1;
    static constexpr int kMaxSahDepth = 64;  ///< below this depth splits are median splits

private:
    /// The traversal, for instruction set Isa (bvh_traverse.h).
    template <typename Isa, bool AnyHit, typename LeafFn>
    NT_ALWAYS_INLINE bool traverse_body(Ray& ray, LeafFn& leaf) const;
};

}  // namespace ntraycer

#include "ntraycer/accel/bvh_traverse.h"
