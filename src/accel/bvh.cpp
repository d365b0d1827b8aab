#include "ntraycer/accel/bvh.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>
#include <tbb/parallel_reduce.h>
#include <tbb/task_group.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <functional>
#include <memory>

#include "ntraycer/core/error.h"

namespace ntraycer {
namespace {

constexpr int kBins = 32;

/// A centroid's bin on each axis: (c - lo) x scale, clamped to [0, kBins - 1] by max(f, 0) (which
/// maps NaN and negatives to 0: _mm_max_ps returns its second operand on NaN) and min(., 31), then
/// truncated. Used by the binning pass and by the partition, so both agree on every primitive.
[[gnu::always_inline]] inline __m128i bin_of(__m128 c, __m128 lo, __m128 scale) {
    const __m128 f = _mm_mul_ps(_mm_sub_ps(c, lo), scale);
    return _mm_cvttps_epi32(_mm_min_ps(_mm_max_ps(f, _mm_setzero_ps()), _mm_set1_ps(float(kBins - 1))));
}

/// A primitive's box for the builder: two SSE registers (lane 3 unused), so a box is two
/// aligned loads and its centroid one add and one multiply.
struct alignas(32) BuildBox {
    __m128 lo, hi;
};

#define NT_PART_INLINE __attribute__((always_inline))

/// Box and centroid bounds of a set of primitives, in SSE registers.
struct Bounds {
    __m128 lo = _mm_set1_ps(kInfinity), hi = _mm_set1_ps(-kInfinity);
    __m128 clo = _mm_set1_ps(kInfinity), chi = _mm_set1_ps(-kInfinity);
    // Operand order as glm::min(lo, p) / glm::max(hi, p): the same bits as Aabb::extend.
    [[gnu::always_inline]] void add(const BuildBox& b, __m128 c) {
        lo = _mm_min_ps(b.lo, lo);
        hi = _mm_max_ps(b.hi, hi);
        clo = _mm_min_ps(c, clo);
        chi = _mm_max_ps(c, chi);
    }
    /// add(b, c) where `skip` is all zeros, nothing where it is all ones, without a branch: a
    /// value OR all-ones bits is NaN, and min / max return their second operand (the bound) on
    /// NaN; the operand order is add's, so the same bits.
    [[gnu::always_inline]] void add_unless(const BuildBox& b, __m128 c, __m128 skip) {
        lo = _mm_min_ps(_mm_or_ps(b.lo, skip), lo);
        hi = _mm_max_ps(_mm_or_ps(b.hi, skip), hi);
        clo = _mm_min_ps(_mm_or_ps(c, skip), clo);
        chi = _mm_max_ps(_mm_or_ps(c, skip), chi);
    }
};

inline Vec3 to_vec3(__m128 v) {
    alignas(16) float f[4];
    _mm_store_ps(f, v);
    return Vec3(f[0], f[1], f[2]);
}
/// Aabb::half_area of (lo, hi) with the same operations in the same order (so the same bits):
/// the SAH sweep runs on SSE registers (in scalar Aabb form it took 2/3 of the build: rdtsc).
[[gnu::always_inline]] inline float half_area(__m128 lo, __m128 hi) {
    // max(0, d) as glm::max(d, 0): returns d unless d < 0.
    const __m128 e = _mm_max_ps(_mm_setzero_ps(), _mm_sub_ps(hi, lo));
    const float ex = _mm_cvtss_f32(e), ey = _mm_cvtss_f32(_mm_shuffle_ps(e, e, 0x55)),
                ez = _mm_cvtss_f32(_mm_shuffle_ps(e, e, 0xAA));
    return ex * ey + ey * ez + ez * ex;
}
/// Centroid as Aabb::center computes it: 0.5 * (lo + hi).
[[gnu::always_inline]] inline __m128 centroid(const BuildBox& b) {
    return _mm_mul_ps(_mm_set1_ps(0.5f), _mm_add_ps(b.lo, b.hi));
}

/// The bins of one node on all three axes: per bin the bounds of the boxes whose centroids fall
/// in it, and their count. Every bin is initialised (clear), then each primitive updated in its
/// bin on each axis without a branch (add). (Small nodes used to set a bin on its first
/// primitive instead, saving the 96 initial stores for a test per axis and primitive; in nodes
/// of up to 64 primitives, binning this way takes about 30 % less time than that test did even
/// branch-free: rdtsc, 1M triangles.) Which bins are used comes from the counts after.
struct alignas(32) Bins {
    BuildBox box[3 * kBins];
    alignas(16) uint32_t count[3 * kBins];

    void clear() {
        for (int j = 0; j < 3 * kBins; ++j) {
            box[j].lo = _mm_set1_ps(kInfinity);
            box[j].hi = _mm_set1_ps(-kInfinity);
        }
        std::memset(count, 0, sizeof(count));
    }
    static Bins empty() {
        Bins b;
        b.clear();
        return b;
    }
    /// Bins primitives ord[begin, end), each into its bin on every axis, without a branch.
    [[gnu::always_inline]] void add(const BuildBox* pb, const uint32_t* ord, uint32_t begin, uint32_t end,
                                    __m128 vclo, __m128 scale) {
        const __m128i axis_base = _mm_setr_epi32(0, kBins, 2 * kBins, 0);
        for (uint32_t i = begin; i < end; ++i) {
            const BuildBox& b = pb[ord[i]];
            const __m128i k = _mm_add_epi32(bin_of(centroid(b), vclo, scale), axis_base);
            const int j[3] = {_mm_cvtsi128_si32(k), _mm_extract_epi32(k, 1), _mm_extract_epi32(k, 2)};
            for (int a = 0; a < 3; ++a) {
                box[j[a]].lo = _mm_min_ps(b.lo, box[j[a]].lo);
                box[j[a]].hi = _mm_max_ps(b.hi, box[j[a]].hi);
                count[j[a]]++;
            }
        }
    }
    /// Adds the bins of the primitives that come after these (the same bits as binning them
    /// here in order: on equal values, +0 against -0, min and max keep this side's, as the
    /// loop above keeps the bin's earlier value).
    void merge(const Bins& later) {
        for (int j = 0; j < 3 * kBins; ++j) {
            box[j].lo = _mm_min_ps(later.box[j].lo, box[j].lo);
            box[j].hi = _mm_max_ps(later.box[j].hi, box[j].hi);
            count[j] += later.count[j];
        }
    }
};

/// Top-down binned-SAH builder. Per node it makes two passes over its primitives: one bins them
/// on all three axes at once, one partitions them and gathers both children's box and centroid
/// bounds on the way (so a child never rescans its range for bounds). The split decisions, and
/// so the tree, are those of the earlier builder that made five passes (bounds, three binning
/// passes, std::partition); measured 1M triangles: see docs/performance-log.md.
class Builder {
public:
    Builder(std::span<const Aabb> boxes, const BvhBuildOptions& opt, Bvh& out)
        : n_(boxes.size()), opt_(opt), out_(out) {
        if (opt.cost_block > 0 && (opt.cost_block & (opt.cost_block - 1)) == 0)
            cb_shift_ = __builtin_ctz(opt.cost_block);
        pb_.reset(new BuildBox[n_]);
        out_.order.resize(n_);
        tbb::parallel_for(tbb::blocked_range<size_t>(0, n_, 1 << 14), [&](const auto& r) {
            for (size_t i = r.begin(); i < r.end(); ++i) {
                const Aabb& b = boxes[i];
                pb_[i].lo = _mm_setr_ps(b.lo.x, b.lo.y, b.lo.z, 0.f);
                pb_[i].hi = _mm_setr_ps(b.hi.x, b.hi.y, b.hi.z, 0.f);
                out_.order[i] = uint32_t(i);
            }
        });
    }

    /// Builds; returns the binary nodes (root first) and their count.
    std::unique_ptr<BvhNode[]> run(size_t& count) {
        // 2n - 1 nodes at most, allocated without initialising: only the pages of the nodes
        // actually made (about n / 2 with SAH leaves) are ever touched.
        nodes_.reset(new BvhNode[n_ > 0 ? 2 * n_ - 1 : 1]);
        cap_ = n_ > 0 ? 2 * n_ - 1 : 1;
        next_node_.store(1);
        if (n_ == 0) {
            nodes_[0] = BvhNode{Vec3(0.f), 0, Vec3(0.f), 0};
            count = 1;
            return std::move(nodes_);
        }
        Bounds root = tbb::parallel_reduce(
            tbb::blocked_range<size_t>(0, n_, 1 << 14), Bounds(),
            [&](const auto& r, Bounds acc) {
                for (size_t i = r.begin(); i < r.end(); ++i) acc.add(pb_[i], centroid(pb_[i]));
                return acc;
            },
            [](Bounds a, const Bounds& b) {
                a.lo = _mm_min_ps(b.lo, a.lo);
                a.hi = _mm_max_ps(b.hi, a.hi);
                a.clo = _mm_min_ps(b.clo, a.clo);
                a.chi = _mm_max_ps(b.chi, a.chi);
                return a;
            });
        tbb::task_group tg;
        build(0, 0, uint32_t(n_), root, 1, tg);
        tg.wait();
        count = next_node_.load();
        return std::move(nodes_);
    }

private:
    /// opt_.leaf_cost(n), with a shift instead of the division when cost_block is a power of
    /// two (1 and 4 are the defaults): the SAH sweep evaluates it at every candidate split.
    float leaf_cost(uint32_t n) const {
        return cb_shift_ >= 0 ? float((n + opt_.cost_block - 1) >> cb_shift_) : opt_.leaf_cost(n);
    }

    static void make_leaf(BvhNode& node, uint32_t begin, uint32_t end) {
        node.first = begin;
        node.count = end - begin;
    }

    void build(uint32_t idx, uint32_t begin, uint32_t end, const Bounds& bd, int depth,
               tbb::task_group& tg) {
        uint32_t* ord = out_.order.data();
        const BuildBox* pb = pb_.get();
        BvhNode& node = nodes_[idx];
        Aabb box{to_vec3(bd.lo), to_vec3(bd.hi)};
        const Vec3 clo = to_vec3(bd.clo), ext = to_vec3(bd.chi) - clo;
        node.lo = box.lo;
        node.hi = box.hi;
        uint32_t n = end - begin;
        // A node that may be a leaf and whose leaf costs no more than a node visit becomes one
        // without binning: any split costs at least the visit (the children's SAH term is never
        // negative), and without a split a node of up to max_leaf_size is a leaf anyway. (With
        // cost_block 4, every node of 1 to 4 primitives; the same tree as binning it first.)
        if (n == 1 || (!opt_.collapse_leaves && n <= opt_.max_leaf_size && opt_.leaf_cost(n) <= opt_.traversal_cost))
            return make_leaf(node, begin, end);

        uint32_t mid = begin;
        bool split_found = false;
        Bounds left, right;
        if (depth < Bvh::kMaxSahDepth && max_component(ext) > 0.f) {
            // Binned SAH over the three axes, binned in one pass. A denormal extent makes the
            // scale infinite (found by fuzzing): such an axis is binned (bin_of is safe for
            // inf and NaN) but never chosen.
            bool axis_ok[3];
            alignas(16) float scale_f[4] = {0.f, 0.f, 0.f, 0.f};
            for (int a = 0; a < 3; ++a) {
                scale_f[a] = float(kBins) / ext[a];
                axis_ok[a] = ext[a] > 0.f && std::isfinite(scale_f[a]);
                if (!axis_ok[a]) scale_f[a] = 0.f;
            }
            const __m128 scale = _mm_load_ps(scale_f);
            const __m128 vclo = _mm_setr_ps(clo.x, clo.y, clo.z, 0.f);
            Bins bins;
            if (n >= opt_.parallel_binning) {
                // A large node (the top of the tree) is binned in parallel: one thread alone
                // would bin it while the others wait for the children it makes. Bins merge
                // exactly (min, max and sums, in order), so the bins and the tree are the same.
                bins = tbb::parallel_reduce(
                    tbb::blocked_range<uint32_t>(begin, end, std::max(opt_.parallel_binning / 4, 64u)), Bins::empty(),
                    [&](const tbb::blocked_range<uint32_t>& r, Bins acc) {
                        acc.add(pb, ord, r.begin(), r.end(), vclo, scale);
                        return acc;
                    },
                    [](Bins a, const Bins& b) {
                        a.merge(b);
                        return a;
                    });
            } else {
                bins.clear();
                bins.add(pb, ord, begin, end, vclo, scale);
            }
            const auto& bin_count = bins.count;
            uint32_t bin_used[3] = {0, 0, 0};  // bit b: bin b of the axis is not empty
            for (int a = 0; a < 3; ++a)
                for (int q = 0; q < kBins; q += 4) {
                    const __m128i c = _mm_load_si128(reinterpret_cast<const __m128i*>(bin_count + a * kBins + q));
                    const int empty = _mm_movemask_ps(_mm_castsi128_ps(_mm_cmpeq_epi32(c, _mm_setzero_si128())));
                    bin_used[a] |= uint32_t(~empty & 15) << q;
                }
            float best_cost = kInfinity;
            int best_axis = -1, best_bin = -1;
            // The sweep visits only the non-empty bins: a candidate split after an empty bin
            // has the same sides, so the same cost, as the one after the last non-empty bin
            // before it, which comes first and wins the tie (cost < best_cost): the same
            // choice as a sweep over all bins, at a fraction of the work in small nodes.
            for (int axis = 0; axis < 3; ++axis) {
                if (!axis_ok[axis]) continue;
                int used[kBins], m = 0;
                for (uint32_t u = bin_used[axis]; u; u &= u - 1) used[m++] = __builtin_ctz(u);
                float right_cost[kBins];  // area x leaf cost of the bins from j on
                __m128 alo = _mm_set1_ps(kInfinity), ahi = _mm_set1_ps(-kInfinity);
                uint32_t cnt = 0;
                for (int j = m - 1; j > 0; --j) {
                    const int b = used[j];
                    alo = _mm_min_ps(bins.box[axis * kBins + b].lo, alo);
                    ahi = _mm_max_ps(bins.box[axis * kBins + b].hi, ahi);
                    cnt += bin_count[axis * kBins + b];
                    right_cost[j] = half_area(alo, ahi) * leaf_cost(cnt);
                }
                alo = _mm_set1_ps(kInfinity);
                ahi = _mm_set1_ps(-kInfinity);
                cnt = 0;
                for (int j = 0; j + 1 < m; ++j) {
                    const int b = used[j];
                    alo = _mm_min_ps(bins.box[axis * kBins + b].lo, alo);
                    ahi = _mm_max_ps(bins.box[axis * kBins + b].hi, ahi);
                    cnt += bin_count[axis * kBins + b];
                    float cost = half_area(alo, ahi) * leaf_cost(cnt) + right_cost[j + 1];
                    if (cost < best_cost) {
                        best_cost = cost;
                        best_axis = axis;
                        best_bin = b;
                    }
                }
            }
            if (best_axis >= 0) {
                float parent_area = box.half_area();
                float split_cost =
                    opt_.traversal_cost + (parent_area > 0.f ? best_cost / parent_area : opt_.leaf_cost(n));
                if (!opt_.collapse_leaves && n <= opt_.max_leaf_size && opt_.leaf_cost(n) <= split_cost)
                    return make_leaf(node, begin, end);
                // Left: the centroid's bin on the split axis is best_bin or lower, so the left
                // side's size is known from the bins. std::partition (libstdc++, bidirectional)
                // swaps the k-th right-goer of [begin, mid) with the k-th left-goer of
                // [mid, end) counted from the back. That order is kept (the leaf order is the
                // reference's), without std::partition's branch on every primitive's side,
                // which the 100k mesh's random foliage mispredicts: each primitive is classified
                // once and added to its side's bounds, its position listed if misplaced, and the
                // listed pairs swapped (below).
                uint32_t nl = 0;
                for (int b = 0; b <= best_bin; ++b) nl += bin_count[best_axis * kBins + b];
                mid = begin + nl;
                const __m128i best = _mm_set1_epi32(best_bin);
                // pshufb control that copies the split axis's lane to all four.
                const __m128i bcast = _mm_set1_epi32(0x03020100 + 0x04040404 * best_axis);
                const __m128 ones = _mm_castsi128_ps(_mm_set1_epi32(-1));
                // Classifies primitive ord[i], adds it to its side's bounds and returns 1 if it
                // goes right. Masked: both sides' bounds take it under a mask (add_unless),
                // without a branch; else a branch on the side picks the bounds.
                auto classify = [&](uint32_t i, auto masked) NT_PART_INLINE {
                    const BuildBox& b = pb[ord[i]];
                    const __m128 c = centroid(b);
                    const __m128i k = _mm_shuffle_epi8(bin_of(c, vclo, scale), bcast);
                    const __m128 r = _mm_castsi128_ps(_mm_cmpgt_epi32(k, best));  // all lanes: goes right
                    if constexpr (decltype(masked)::value) {
                        left.add_unless(b, c, r);
                        right.add_unless(b, c, _mm_xor_ps(r, ones));
                        return uint32_t(_mm_movemask_ps(r) & 1);
                    } else {
                        const uint32_t goes_right = uint32_t(_mm_movemask_ps(r) & 1);
                        if (goes_right)  // (a reference chosen by ?: kept both sides in memory)
                            right.add(b, c);
                        else
                            left.add(b, c);
                        return goes_right;
                    }
                };
                // The front [begin, mid) and the back [mid, end) are classified in blocks of
                // kPartBlock positions, front to back and back to front, each block listing its
                // misplaced positions; listed pairs are swapped in order as both sides have them
                // (BlockQuicksort's scheme, Edelkamp and Weiss 2016). The lists stay in L1.
                // A block is classified with the branch on the side where the block before it
                // on its side changed sides at most kPartBlock / 8 times (coherent input, as a
                // mesh in its own order near the root, where the branch is predicted and
                // cheaper), else masked (so the first block of each side is masked).
                constexpr uint32_t kPartBlock = 64;
                uint32_t fl[kPartBlock], bl[kPartBlock];
                uint32_t fi = begin, bi = end;  // next front position; one past the next back one
                uint32_t fs = 0, fn = 0, bs = 0, bn = 0;  // listed: fl[fs, fn), bl[bs, bn)
                uint32_t f_changes = kPartBlock, b_changes = kPartBlock, f_last = 0, b_last = 1;
                auto fill_front = [&](auto masked) NT_PART_INLINE {
                    uint32_t changes = 0, last = f_last;
                    for (const uint32_t lim = std::min(mid, fi + kPartBlock); fi < lim; ++fi) {
                        fl[fn] = fi;
                        const uint32_t r = classify(fi, masked);
                        fn += r;
                        changes += r ^ last;
                        last = r;
                    }
                    f_changes = changes;
                    f_last = last;
                };
                auto fill_back = [&](auto masked) NT_PART_INLINE {
                    uint32_t changes = 0, last = b_last;
                    for (const uint32_t lim = std::max(mid, bi - std::min(bi, kPartBlock)); bi > lim;) {
                        --bi;
                        bl[bn] = bi;
                        const uint32_t r = classify(bi, masked);
                        bn += r ^ 1u;
                        changes += r ^ last;
                        last = r;
                    }
                    b_changes = changes;
                    b_last = last;
                };
                for (;;) {
                    if (fs == fn && fi < mid) {
                        fs = fn = 0;
                        if (f_changes <= kPartBlock / 8)
                            fill_front(std::false_type{});
                        else
                            fill_front(std::true_type{});
                    }
                    if (bs == bn && bi > mid) {
                        bs = bn = 0;
                        if (b_changes <= kPartBlock / 8)
                            fill_back(std::false_type{});
                        else
                            fill_back(std::true_type{});
                    }
                    const uint32_t k = std::min(fn - fs, bn - bs);
                    for (uint32_t j = 0; j < k; ++j) std::swap(ord[fl[fs + j]], ord[bl[bs + j]]);
                    fs += k;
                    bs += k;
                    if (fi == mid && bi == mid && fs == fn && bs == bn) break;
                    // A side with listed positions waits for the other, which must have some
                    // left to classify (the bins' count of the left side is exact).
                    NT_CHECK(!((fs != fn && bs == bn && bi == mid) || (bs != bn && fs == fn && fi == mid)));
                }
                split_found = mid > begin && mid < end;
            }
        }
        if (!split_found) {
            if (n <= opt_.max_leaf_size) return make_leaf(node, begin, end);
            // Median split along the largest centroid axis (or by index if all coincide).
            int axis = Aabb{clo, clo + ext}.largest_axis();
            mid = begin + n / 2;
            auto cen = [&](uint32_t i) {
                alignas(16) float c[4];
                _mm_store_ps(c, centroid(pb[i]));
                return c[axis];
            };
            std::nth_element(ord + begin, ord + mid, ord + end,
                             [&](uint32_t a, uint32_t b) { return cen(a) < cen(b); });
            left = right = Bounds();
            for (uint32_t i = begin; i < mid; ++i) left.add(pb[ord[i]], centroid(pb[ord[i]]));
            for (uint32_t i = mid; i < end; ++i) right.add(pb[ord[i]], centroid(pb[ord[i]]));
        }
        uint32_t child = next_node_.fetch_add(2);
        NT_CHECK(child + 1 < cap_);
        node.first = child;
        node.count = 0;
        if (n > opt_.parallel_threshold) {
            tg.run([=, this, &tg] { build(child, begin, mid, left, depth + 1, tg); });
            build(child + 1, mid, end, right, depth + 1, tg);
        } else {
            build(child, begin, mid, left, depth + 1, tg);
            build(child + 1, mid, end, right, depth + 1, tg);
        }
    }

    size_t n_;
    const BvhBuildOptions& opt_;
    int cb_shift_ = -1;  ///< log2(opt_.cost_block) if it is a power of two, else -1
    Bvh& out_;
    std::unique_ptr<BuildBox[]> pb_;
    std::unique_ptr<BvhNode[]> nodes_;
    size_t cap_ = 0;
    std::atomic<uint32_t> next_node_{1};
};

}  // namespace

namespace {

/// Collapses the binary tree into 8-wide nodes by the SAH-optimal collapse of Ylitie, Karras
/// and Laine (HPG 2017, "Efficient incoherent ray traversal on GPUs through compressed wide
/// BVHs"): dynamic programming over the binary tree finds, for every binary node and every
/// number j <= 8 of child slots it may fill in its wide parent, the cheapest way to fill them
/// with the build's SAH costs (a node visit traversal_cost, a leaf leaf_cost(n), each times
/// its box's area): the node in one slot (a leaf stays a leaf, an inner node becomes a wide node
/// or, if its subtree fits one, a leaf), or its two children sharing the j slots. With the
/// builder's leaves (BvhBuildOptions::collapse_leaves off) a merged leaf never wins, since the
/// builder split only where the split was cheaper by a node visit; with collapse_leaves the
/// builder splits down to single primitives and the leaves are chosen here, where a split into
/// a wide node's free slots costs no visit (scenes/cornell.json: three walls had shared a leaf
/// whose box is the whole room, tested by every ray). The greedy collapse this replaces (open
/// the largest inner child until eight) left 47 % of the slots empty on 1M triangles; the
/// optimal one needs 35 % fewer nodes (docs/performance-log.md).
class Collapser {
public:
    Collapser(const BvhNode* bin, size_t count, const BvhBuildOptions& opt, std::vector<BvhWideNode>& wide)
        : bin_(bin), count_(count), opt_(opt), wide_(wide) {}

    /// The plan runs bottom-up and the wide nodes are written top-down, both as parallel tasks
    /// near the root: each wide node's place is known from its subtree's node count, so the
    /// array is the serial depth-first order whatever the task order.
    void run() {
        wide_.clear();
        if (count_ == 0) return;
        plan_.reset(new Plan[count_]);
        plan(0, 0);
        if (bin_[0].count == 0) {
            wide_.resize(plan_[0].wide_count);
            uint32_t kids[kBvhWidth];
            const int k = slots(0, kids);
            write(0, kids, k, 0);
        } else {  // the root is a leaf: one wide node with one child
            wide_.resize(1);
            const uint32_t kids[kBvhWidth] = {0};
            write(0, kids, 1, 0);
        }
    }

private:
    /// Per binary node: cost[j - 1], the cheapest way to fill at most j slots (j = 1..7), and
    /// how: split[j - 1] = k > 0 (j >= 2) gives k slots to the left child and j - k to the
    /// right, 0 fewer slots; in one slot an inner node is a wide node, or a leaf of its whole
    /// subtree where split[0] = 1 (split[0] is otherwise unused). split8 divides a wide node's
    /// eight slots between the children; wide_count is the number of wide nodes the node makes
    /// as a wide node (with its subtree); prims the primitives of its subtree.
    struct Plan {
        float cost[kBvhWidth - 1];
        uint8_t split[kBvhWidth - 1];
        uint8_t split8;
        uint32_t wide_count;
        uint32_t prims;
    };
    static_assert(sizeof(Plan) == 44, "RenderScene::estimate_build_bytes counts 44 bytes per binary node");
    /// Binary (plan) and wide (write) depths above which subtrees run as parallel tasks.
    static constexpr int kPlanTaskDepth = 8, kWriteTaskDepth = 3;

    static float area(const BvhNode& n) {
        Vec3 e = n.hi - n.lo;
        return e.x * e.y + e.y * e.z + e.z * e.x;
    }

    /// Best division of j slots (2 <= j <= 8) between the children of inner node n.
    std::pair<float, int> divide(uint32_t n, int j) const {
        const Plan& l = plan_[bin_[n].first];
        const Plan& r = plan_[bin_[n].first + 1];
        float best = kInfinity;
        int best_k = 1;
        for (int k = 1; k < j; ++k) {
            const float c = l.cost[k - 1] + r.cost[j - k - 1];
            if (c < best) {
                best = c;
                best_k = k;
            }
        }
        return {best, best_k};
    }

    /// The dynamic programme for the subtree of binary node n, children first.
    void plan(uint32_t n, int depth) {
        const BvhNode& b = bin_[n];
        Plan& p = plan_[n];
        const float a = area(b);
        if (b.count > 0) {
            p.split8 = 0;
            p.wide_count = 0;
            p.prims = b.count;
            for (int j = 0; j < kBvhWidth - 1; ++j) {
                p.cost[j] = a * opt_.leaf_cost(b.count);
                p.split[j] = 0;
            }
            return;
        }
        if (depth < kPlanTaskDepth)
            tbb::parallel_invoke([&] { plan(b.first, depth + 1); }, [&] { plan(b.first + 1, depth + 1); });
        else {
            plan(b.first, depth + 1);
            plan(b.first + 1, depth + 1);
        }
        const auto [div8, k8] = divide(n, kBvhWidth);
        p.split8 = uint8_t(k8);
        p.prims = plan_[b.first].prims + plan_[b.first + 1].prims;
        p.cost[0] = a * opt_.traversal_cost + div8;
        p.split[0] = 0;
        // The whole subtree as one leaf, where it fits one and costs less than the wide node.
        if (p.prims <= opt_.max_leaf_size) {
            const float as_leaf = a * opt_.leaf_cost(p.prims);
            if (as_leaf < p.cost[0]) {
                p.cost[0] = as_leaf;
                p.split[0] = 1;
            }
        }
        for (int j = 2; j < kBvhWidth; ++j) {
            const auto [c, k] = divide(n, j);
            const bool use_split = c < p.cost[j - 2];
            p.cost[j - 1] = use_split ? c : p.cost[j - 2];
            p.split[j - 1] = use_split ? uint8_t(k) : 0;
        }
        uint32_t kids[kBvhWidth];
        const int k = slots(n, kids);
        p.wide_count = 1;
        for (int c = 0; c < k; ++c) p.wide_count += slot_wide_count(kids[c]);
    }

    /// Whether binary node n fills its slot as a leaf: a binary leaf, or a subtree made one.
    bool is_leaf_slot(uint32_t n) const { return bin_[n].count > 0 || plan_[n].split[0] == 1; }
    /// Wide nodes binary node n makes in one slot.
    uint32_t slot_wide_count(uint32_t n) const { return is_leaf_slot(n) ? 0 : plan_[n].wide_count; }
    /// The first primitive slot (in order) of binary node n's subtree: its leftmost leaf's.
    uint32_t first_prim(uint32_t n) const {
        while (bin_[n].count == 0) n = bin_[n].first;
        return bin_[n].first;
    }

    /// Appends the slots binary node n fills when given j slots.
    void gather(uint32_t n, int j, uint32_t* out, int& k) const {
        const Plan& p = plan_[n];
        while (j > 1 && p.split[j - 1] == 0) --j;
        if (j == 1) {
            out[k++] = n;
            return;
        }
        const int left = p.split[j - 1];
        gather(bin_[n].first, left, out, k);
        gather(bin_[n].first + 1, j - left, out, k);
    }

    /// The slots of the wide node for inner binary node n (its eight divided as planned).
    int slots(uint32_t n, uint32_t (&kids)[kBvhWidth]) const {
        int k = 0;
        const int left = plan_[n].split8;
        gather(bin_[n].first, left, kids, k);
        gather(bin_[n].first + 1, kBvhWidth - left, kids, k);
        return k;
    }

    /// Writes wide node `at` with the given slots, then the wide nodes of its inner slots,
    /// each subtree right after the one before it.
    void write(uint32_t at, const uint32_t (&kids)[kBvhWidth], int k, int depth) {
        BvhWideNode& w = wide_[at];
        uint32_t next = at + 1;
        for (int c = 0; c < kBvhWidth; ++c) {
            if (c >= k) {
                w.set_empty(c);
                continue;
            }
            const BvhNode& b = bin_[kids[c]];
            if (is_leaf_slot(kids[c])) {
                w.set_slot(c, b.lo, b.hi, first_prim(kids[c]), plan_[kids[c]].prims);
            } else {
                w.set_slot(c, b.lo, b.hi, next, 0);
                next += plan_[kids[c]].wide_count;
            }
        }
        auto child = [&](int c) {
            uint32_t grand[kBvhWidth];
            const int gk = slots(kids[c], grand);
            write(w.child[c], grand, gk, depth + 1);
        };
        if (depth < kWriteTaskDepth) {
            tbb::task_group tg;
            for (int c = 0; c < k; ++c)
                if (w.count[c] == 0) tg.run([&child, c] { child(c); });
            tg.wait();
        } else {
            for (int c = 0; c < k; ++c)
                if (w.count[c] == 0) child(c);
        }
    }

    const BvhNode* bin_;
    size_t count_;
    const BvhBuildOptions& opt_;
    std::vector<BvhWideNode>& wide_;
    std::unique_ptr<Plan[]> plan_;
};

}  // namespace

Bvh Bvh::build(std::span<const Aabb> boxes, const BvhBuildOptions& opt) {
    NT_CHECK(boxes.size() < (1ull << 31));
    Bvh bvh;
    size_t count = 0;
    std::unique_ptr<BvhNode[]> bin = Builder(boxes, opt, bvh).run(count);
    bvh.binary_nodes = count;
    if (!boxes.empty()) Collapser(bin.get(), count, opt, bvh.wide).run();
    if (opt.keep_binary) bvh.nodes.assign(bin.get(), bin.get() + count);
    return bvh;
}

int Bvh::depth() const {
    std::function<int(uint32_t)> rec = [&](uint32_t i) -> int {
        int d = 0;
        for (int c = 0; c < kBvhWidth; ++c)
            if (wide[i].count[c] == 0) d = std::max(d, rec(wide[i].child[c]));
        return 1 + d;
    };
    return wide.empty() ? 0 : rec(0);
}

std::vector<BvhLeafRef> Bvh::leaves() const {
    std::vector<BvhLeafRef> out;
    // Depth first in child order: every child slot goes on the stack (last first), a leaf is
    // listed when it comes off. For the trees build() makes that is slot order.
    std::vector<std::pair<uint32_t, uint32_t>> stack;  // (node, child slot)
    auto push_children = [&](uint32_t node) {
        for (int c = kBvhWidth - 1; c >= 0; --c)
            if (wide[node].count[c] != BvhWideNode::kEmpty) stack.push_back({node, uint32_t(c)});
    };
    if (!wide.empty()) push_children(0);
    while (!stack.empty()) {
        const auto [node, c] = stack.back();
        stack.pop_back();
        const BvhWideNode& n = wide[node];
        if (n.count[c] == 0)
            push_children(n.child[c]);
        else
            out.push_back({node, c, n.child[c], n.count[c]});
    }
    auto by_first = [](const BvhLeafRef& a, const BvhLeafRef& b) { return a.first < b.first; };
    if (!std::is_sorted(out.begin(), out.end(), by_first)) std::sort(out.begin(), out.end(), by_first);
    return out;
}

}  // namespace ntraycer
