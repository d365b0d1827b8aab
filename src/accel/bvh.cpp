#include "ntraycer/accel/bvh.h"

#include <tbb/task_group.h>

#include <algorithm>
#include <atomic>
#include <functional>

#include "ntraycer/core/error.h"

namespace ntraycer {
namespace {

constexpr int kBins = 32;

/// Bin of a scaled centroid offset, clamped to [0, kBins) (NaN goes to bin 0, never to UB).
inline int bin_index(float f) { return f >= float(kBins - 1) ? kBins - 1 : f > 0.f ? int(f) : 0; }

struct Bin {
    Aabb box;
    uint32_t count = 0;
};

class Builder {
public:
    Builder(std::span<const Aabb> boxes, const BvhBuildOptions& opt, Bvh& out)
        : boxes_(boxes), opt_(opt), out_(out) {
        centroids_.resize(boxes.size());
        for (size_t i = 0; i < boxes.size(); ++i) centroids_[i] = boxes[i].center();
    }

    void run() {
        size_t n = boxes_.size();
        out_.order.resize(n);
        for (size_t i = 0; i < n; ++i) out_.order[i] = uint32_t(i);
        out_.nodes.resize(n > 0 ? 2 * n - 1 : 1);
        next_node_.store(1);
        if (n == 0) {
            out_.nodes[0] = BvhNode{Vec3(0.f), 0, Vec3(0.f), 0};
            out_.nodes.resize(1);
            return;
        }
        tbb::task_group tg;
        build(0, 0, uint32_t(n), 1, tg);
        tg.wait();
        out_.nodes.resize(next_node_.load());
    }

private:
    void make_leaf(BvhNode& node, uint32_t begin, uint32_t end) {
        node.first = begin;
        node.count = end - begin;
    }

    void build(uint32_t idx, uint32_t begin, uint32_t end, int depth, tbb::task_group& tg) {
        uint32_t* ord = out_.order.data();
        Aabb box, cbox;
        for (uint32_t i = begin; i < end; ++i) {
            box.extend(boxes_[ord[i]]);
            cbox.extend(centroids_[ord[i]]);
        }
        BvhNode& node = out_.nodes[idx];
        node.lo = box.lo;
        node.hi = box.hi;
        uint32_t n = end - begin;
        if (n == 1) return make_leaf(node, begin, end);

        uint32_t mid = begin;
        bool split_found = false;
        Vec3 ext = cbox.diagonal();
        if (depth < Bvh::kMaxSahDepth && max_component(ext) > 0.f) {
            // Binned SAH over the three axes.
            float best_cost = kInfinity;
            int best_axis = -1, best_bin = -1;
            for (int axis = 0; axis < 3; ++axis) {
                float scale = float(kBins) / ext[axis];
                // A denormal extent makes the scale infinite (found by fuzzing): skip the axis.
                if (!(ext[axis] > 0.f) || !std::isfinite(scale)) continue;
                Bin bins[kBins];
                for (uint32_t i = begin; i < end; ++i) {
                    int b = bin_index((centroids_[ord[i]][axis] - cbox.lo[axis]) * scale);
                    bins[b].count++;
                    bins[b].box.extend(boxes_[ord[i]]);
                }
                float right_area[kBins];
                uint32_t right_count[kBins];
                Aabb acc;
                uint32_t cnt = 0;
                for (int b = kBins - 1; b > 0; --b) {
                    acc.extend(bins[b].box);
                    cnt += bins[b].count;
                    right_area[b] = acc.half_area();
                    right_count[b] = cnt;
                }
                acc = Aabb();
                cnt = 0;
                for (int b = 0; b < kBins - 1; ++b) {
                    acc.extend(bins[b].box);
                    cnt += bins[b].count;
                    if (cnt == 0 || right_count[b + 1] == 0) continue;
                    float cost = acc.half_area() * float(cnt) +
                                 right_area[b + 1] * float(right_count[b + 1]);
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
                    opt_.traversal_cost + (parent_area > 0.f ? best_cost / parent_area : float(n));
                if (n <= opt_.max_leaf_size && float(n) <= split_cost)
                    return make_leaf(node, begin, end);
                float scale = float(kBins) / ext[best_axis];
                float lo = cbox.lo[best_axis];
                uint32_t* p = std::partition(ord + begin, ord + end, [&](uint32_t i) {
                    return bin_index((centroids_[i][best_axis] - lo) * scale) <=
                           best_bin;
                });
                mid = uint32_t(p - ord);
                split_found = mid > begin && mid < end;
            }
        }
        if (!split_found) {
            if (n <= opt_.max_leaf_size) return make_leaf(node, begin, end);
            // Median split along the largest centroid axis (or by index if all coincide).
            int axis = cbox.largest_axis();
            mid = begin + n / 2;
            std::nth_element(ord + begin, ord + mid, ord + end, [&](uint32_t a, uint32_t b) {
                return centroids_[a][axis] < centroids_[b][axis];
            });
        }
        uint32_t left = next_node_.fetch_add(2);
        NT_CHECK(left + 1 < out_.nodes.size());
        node.first = left;
        node.count = 0;
        if (n > opt_.parallel_threshold) {
            tg.run([=, this, &tg] { build(left, begin, mid, depth + 1, tg); });
            build(left + 1, mid, end, depth + 1, tg);
        } else {
            build(left, begin, mid, depth + 1, tg);
            build(left + 1, mid, end, depth + 1, tg);
        }
    }

    std::span<const Aabb> boxes_;
    const BvhBuildOptions& opt_;
    Bvh& out_;
    std::vector<Vec3> centroids_;
    std::atomic<uint32_t> next_node_{1};
};

}  // namespace

namespace {

/// Collapses the binary tree into 4-wide nodes: each wide node takes a binary node's children
/// and repeatedly opens the inner child with the largest surface area until it has four.
class Collapser {
public:
    Collapser(const std::vector<BvhNode>& bin, std::vector<Bvh4Node>& wide) : bin_(bin), wide_(wide) {}

    void run() {
        wide_.clear();
        wide_.reserve(bin_.size() / 2 + 1);
        if (bin_.empty()) return;
        std::vector<uint32_t> root = {0};
        if (bin_[0].count == 0) root = {bin_[0].first, bin_[0].first + 1};
        emit(root);
    }

private:
    static float area(const BvhNode& n) {
        Vec3 e = n.hi - n.lo;
        return e.x * e.y + e.y * e.z + e.z * e.x;
    }
    uint32_t emit(std::vector<uint32_t> kids) {
        while (kids.size() < 4) {
            int best = -1;
            float best_area = -1.f;
            for (size_t i = 0; i < kids.size(); ++i)
                if (bin_[kids[i]].count == 0 && area(bin_[kids[i]]) > best_area) {
                    best = int(i);
                    best_area = area(bin_[kids[i]]);
                }
            if (best < 0) break;
            uint32_t open = kids[size_t(best)];
            kids[size_t(best)] = bin_[open].first;
            kids.push_back(bin_[open].first + 1);
        }
        uint32_t idx = uint32_t(wide_.size());
        wide_.emplace_back();
        for (int c = 0; c < 4; ++c) {
            Bvh4Node& w = wide_[idx];
            if (size_t(c) >= kids.size()) {
                w.lo_x[c] = w.lo_y[c] = w.lo_z[c] = 0.f;
                w.hi_x[c] = w.hi_y[c] = w.hi_z[c] = 0.f;
                w.child[c] = 0;
                w.count[c] = Bvh4Node::kEmpty;
                continue;
            }
            const BvhNode& b = bin_[kids[size_t(c)]];
            w.lo_x[c] = b.lo.x;
            w.lo_y[c] = b.lo.y;
            w.lo_z[c] = b.lo.z;
            w.hi_x[c] = b.hi.x;
            w.hi_y[c] = b.hi.y;
            w.hi_z[c] = b.hi.z;
            if (b.count > 0) {
                w.child[c] = b.first;
                w.count[c] = b.count;
            } else {
                uint32_t child = emit({b.first, b.first + 1});  // may reallocate wide_
                wide_[idx].child[c] = child;
                wide_[idx].count[c] = 0;
            }
        }
        return idx;
    }
    const std::vector<BvhNode>& bin_;
    std::vector<Bvh4Node>& wide_;
};

}  // namespace

Bvh Bvh::build(std::span<const Aabb> boxes, const BvhBuildOptions& opt) {
    NT_CHECK(boxes.size() < (1ull << 31));
    Bvh bvh;
    Builder(boxes, opt, bvh).run();
    bvh.binary_nodes = bvh.nodes.size();
    if (!boxes.empty()) Collapser(bvh.nodes, bvh.wide).run();
    if (!opt.keep_binary) {
        bvh.nodes.clear();
        bvh.nodes.shrink_to_fit();
    }
    return bvh;
}

int Bvh::depth() const {
    std::function<int(uint32_t)> rec = [&](uint32_t i) -> int {
        int d = 0;
        for (int c = 0; c < 4; ++c)
            if (wide[i].count[c] == 0) d = std::max(d, rec(wide[i].child[c]));
        return 1 + d;
    };
    return wide.empty() ? 0 : rec(0);
}

}  // namespace ntraycer
