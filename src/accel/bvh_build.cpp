// The binary BVH build: the stages of bvh_build.h and the top-down recursion over them.
#include "ntraycer/accel/bvh_build.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/task_group.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <memory>

#include "bvh_internal.h"
#include "ntraycer/core/error.h"

namespace ntraycer::bvh_build {

BinFrame BinFrame::of(const Vec3& clo, const Vec3& ext) {
    BinFrame f;
    alignas(16) float scale[4] = {0.f, 0.f, 0.f, 0.f};
    for (int a = 0; a < 3; ++a) {
        scale[a] = float(kBins) / ext[a];
        f.axis_ok[a] = ext[a] > 0.f && std::isfinite(scale[a]);
        if (!f.axis_ok[a]) scale[a] = 0.f;
    }
    f.scale = _mm_load_ps(scale);
    f.lo = _mm_setr_ps(clo.x, clo.y, clo.z, 0.f);
    return f;
}

void Bins::clear() {
    for (int j = 0; j < 3 * kBins; ++j) {
        box[j].lo = _mm_set1_ps(kInfinity);
        box[j].hi = _mm_set1_ps(-kInfinity);
    }
    std::memset(count, 0, sizeof(count));
}

void Bins::merge(const Bins& later) {
    for (int j = 0; j < 3 * kBins; ++j) {
        box[j].lo = _mm_min_ps(later.box[j].lo, box[j].lo);
        box[j].hi = _mm_max_ps(later.box[j].hi, box[j].hi);
        count[j] += later.count[j];
    }
}

Split find_split(const Bins& bins, const BinFrame& f, const LeafCost& leaf_cost) {
    const auto& bin_count = bins.count;
    uint32_t bin_used[3] = {0, 0, 0};  // bit b: bin b of the axis is not empty
    for (int a = 0; a < 3; ++a)
        for (int q = 0; q < kBins; q += 4) {
            const __m128i c =
                _mm_load_si128(reinterpret_cast<const __m128i*>(bin_count + a * kBins + q));
            const int empty =
                _mm_movemask_ps(_mm_castsi128_ps(_mm_cmpeq_epi32(c, _mm_setzero_si128())));
            bin_used[a] |= uint32_t(~empty & 15) << q;
        }
    Split best;
    for (int axis = 0; axis < 3; ++axis) {
        if (!f.axis_ok[axis]) continue;
        int used[kBins], m = 0;
        for (uint32_t u = bin_used[axis]; u; u &= u - 1) used[m++] = __builtin_ctz(u);
        // Right to left: the cost of the bins from used[j] on; then left to right, each
        // candidate's left cost plus the right cost after it.
        float right_cost[kBins];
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
            const float cost = half_area(alo, ahi) * leaf_cost(cnt) + right_cost[j + 1];
            if (cost < best.cost) best = Split{cost, axis, b};
        }
    }
    return best;
}

uint32_t partition(const BuildBox* pb, uint32_t* ord, uint32_t begin, uint32_t end,
                   const Bins& bins, const BinFrame& f, const Split& split, Bounds& left_out,
                   Bounds& right_out) {
    // The bounds are gathered in locals (registers) and stored at the end: through the
    // references, every box load might alias them (__m128 may alias anything).
    Bounds left = left_out, right = right_out;
    // std::partition (libstdc++, bidirectional) swaps the k-th right-goer of [begin, mid) with
    // the k-th left-goer of [mid, end) counted from the back. That order is kept (the leaf order
    // is the reference's), without std::partition's branch on every primitive's side, which
    // random input mispredicts: each primitive is classified once and added to its side's
    // bounds, its position listed if misplaced, and the listed pairs swapped (below).
    uint32_t nl = 0;
    for (int b = 0; b <= split.bin; ++b) nl += bins.count[split.axis * kBins + b];
    const uint32_t mid = begin + nl;
    const __m128i best = _mm_set1_epi32(split.bin);
    // pshufb control that copies the split axis's lane to all four.
    const __m128i bcast = _mm_set1_epi32(0x03020100 + 0x04040404 * split.axis);
    const __m128 ones = _mm_castsi128_ps(_mm_set1_epi32(-1));
    // Classifies primitive ord[i], adds it to its side's bounds and returns 1 if it goes right.
    // Masked: both sides' bounds take it under a mask (add_unless), without a branch; else a
    // branch on the side picks the bounds.
    auto classify = [&](uint32_t i, auto masked) NT_ALWAYS_INLINE {
        const BuildBox& b = pb[ord[i]];
        const __m128 c = centroid(b);
        const __m128i k = _mm_shuffle_epi8(bin_of(c, f), bcast);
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
    // The front [begin, mid) and the back [mid, end) are classified in blocks of kPartBlock
    // positions, front to back and back to front, each block listing its misplaced positions;
    // listed pairs are swapped in order as both sides have them (BlockQuicksort's scheme,
    // Edelkamp and Weiss 2016). The lists stay in L1. A block is classified with the branch on
    // the side where the block before it on its side changed sides at most kPartBlock / 8 times
    // (coherent input, such as a mesh in its own order near the root, where the branch is
    // predicted and cheaper), else masked (so the first block of each side is masked).
    constexpr uint32_t kPartBlock = 64;
    uint32_t fl[kPartBlock], bl[kPartBlock];
    uint32_t fi = begin, bi = end;            // next front position; one past the next back one
    uint32_t fs = 0, fn = 0, bs = 0, bn = 0;  // listed: fl[fs, fn), bl[bs, bn)
    uint32_t f_changes = kPartBlock, b_changes = kPartBlock, f_last = 0, b_last = 1;
    auto fill_front = [&](auto masked) NT_ALWAYS_INLINE {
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
    auto fill_back = [&](auto masked) NT_ALWAYS_INLINE {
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
        // A side with listed positions waits for the other, which must have some left to
        // classify (the bins' count of the left side is exact).
        NT_CHECK(!((fs != fn && bs == bn && bi == mid) || (bs != bn && fs == fn && fi == mid)));
    }
    left_out = left;
    right_out = right;
    return mid;
}

uint32_t median_split(const BuildBox* pb, uint32_t* ord, uint32_t begin, uint32_t end,
                      const Vec3& clo, const Vec3& ext, Bounds& left, Bounds& right) {
    // Along the largest centroid axis (or by index if all coincide).
    const int axis = Aabb{clo, clo + ext}.largest_axis();
    const uint32_t mid = begin + (end - begin) / 2;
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
    return mid;
}

namespace {

/// Top-down binned-SAH builder. Per node it makes two passes over its primitives: one bins them
/// on all three axes at once, one partitions them and gathers both children's box and centroid
/// bounds on the way (so a child never rescans its range for bounds).
class Builder {
public:
    Builder(std::span<const Aabb> boxes, const BvhBuildOptions& opt, std::vector<uint32_t>& order)
        : n_(boxes.size()), opt_(opt), leaf_cost_(opt.cost_block), order_(order) {
        pb_.reset(new BuildBox[n_]);
        order_.resize(n_);
        tbb::parallel_for(tbb::blocked_range<size_t>(0, n_, 1 << 14), [&](const auto& r) {
            for (size_t i = r.begin(); i < r.end(); ++i) {
                const Aabb& b = boxes[i];
                pb_[i].lo = _mm_setr_ps(b.lo.x, b.lo.y, b.lo.z, 0.f);
                pb_[i].hi = _mm_setr_ps(b.hi.x, b.hi.y, b.hi.z, 0.f);
                order_[i] = uint32_t(i);
            }
        });
    }

    /// Builds; returns the binary nodes (root first) and their count.
    std::unique_ptr<BvhNode[]> run(size_t& count) {
        // 2n - 1 nodes at most, allocated without initialising: only the pages of the nodes
        // actually made (about n / 2 with SAH leaves) are ever touched.
        cap_ = n_ > 0 ? 2 * n_ - 1 : 1;
        nodes_.reset(new BvhNode[cap_]);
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
                a.merge(b);
                return a;
            });
        tbb::task_group tg;
        build(0, 0, uint32_t(n_), root, 1, tg);
        tg.wait();
        count = next_node_.load();
        return std::move(nodes_);
    }

private:
    /// Stage 1 for a node: bins its primitives; a large node (the top of the tree) in parallel,
    /// since one thread alone would bin it while the others wait for the children it makes.
    /// Bins merge exactly (min, max and sums, in order), so the bins and the tree are the same.
    Bins bin(uint32_t begin, uint32_t end, const BinFrame& f) const {
        const BuildBox* pb = pb_.get();
        const uint32_t* ord = order_.data();
        if (end - begin < opt_.parallel_binning) {
            Bins bins;
            bins.clear();
            bins.add(pb, ord, begin, end, f);
            return bins;
        }
        return tbb::parallel_reduce(
            tbb::blocked_range<uint32_t>(begin, end, std::max(opt_.parallel_binning / 4, 64u)),
            Bins::empty(),
            [&](const tbb::blocked_range<uint32_t>& r, Bins acc) {
                acc.add(pb, ord, r.begin(), r.end(), f);
                return acc;
            },
            [](Bins a, const Bins& b) {
                a.merge(b);
                return a;
            });
    }

    /// Node idx over primitives [begin, end) with bounds bd: a leaf, or split and recursed into
    /// (children of more than parallel_threshold primitives as tasks).
    void build(uint32_t idx, uint32_t begin, uint32_t end, const Bounds& bd, int depth,
               tbb::task_group& tg) {
        BvhNode& node = nodes_[idx];
        const Aabb box{to_vec3(bd.lo), to_vec3(bd.hi)};
        const Vec3 clo = to_vec3(bd.clo), ext = to_vec3(bd.chi) - clo;
        node.lo = box.lo;
        node.hi = box.hi;
        const uint32_t n = end - begin;
        auto make_leaf = [&] {
            node.first = begin;
            node.count = n;
        };
        const bool may_be_leaf = !opt_.collapse_leaves && n <= opt_.max_leaf_size;
        // A node that may be a leaf and whose leaf costs no more than a node visit becomes one
        // without binning: any split costs at least the visit (the children's SAH term is never
        // negative), and without a split a node of up to max_leaf_size is a leaf anyway.
        if (n == 1 || (may_be_leaf && opt_.leaf_cost(n) <= opt_.traversal_cost)) return make_leaf();

        uint32_t mid = begin;
        Bounds left, right;
        bool split_found = false;
        if (depth < Bvh::kMaxSahDepth && max_component(ext) > 0.f) {
            const BinFrame frame = BinFrame::of(clo, ext);
            const Bins bins = bin(begin, end, frame);
            const Split split = find_split(bins, frame, leaf_cost_);
            if (split.axis >= 0) {
                const float parent_area = box.half_area();
                const float split_cost =
                    opt_.traversal_cost +
                    (parent_area > 0.f ? split.cost / parent_area : opt_.leaf_cost(n));
                if (may_be_leaf && opt_.leaf_cost(n) <= split_cost) return make_leaf();
                mid = partition(pb_.get(), order_.data(), begin, end, bins, frame, split, left,
                                right);
                split_found = mid > begin && mid < end;
            }
        }
        if (!split_found) {
            if (n <= opt_.max_leaf_size) return make_leaf();
            mid = median_split(pb_.get(), order_.data(), begin, end, clo, ext, left, right);
        }
        const uint32_t child = next_node_.fetch_add(2);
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
    LeafCost leaf_cost_;
    std::vector<uint32_t>& order_;
    std::unique_ptr<BuildBox[]> pb_;
    std::unique_ptr<BvhNode[]> nodes_;
    size_t cap_ = 0;
    std::atomic<uint32_t> next_node_{1};
};

}  // namespace

}  // namespace ntraycer::bvh_build

namespace ntraycer::bvh_internal {

std::unique_ptr<BvhNode[]> build_binary(std::span<const Aabb> boxes, const BvhBuildOptions& opt,
                                        std::vector<uint32_t>& order, size_t& count) {
    return bvh_build::Builder(boxes, opt, order).run(count);
}

}  // namespace ntraycer::bvh_internal
