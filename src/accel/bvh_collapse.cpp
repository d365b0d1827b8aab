// The collapse of the binary BVH into the 8-wide tree that traversal uses.
#include <tbb/parallel_invoke.h>
#include <tbb/task_group.h>

#include <memory>

#include "bvh_internal.h"

namespace ntraycer::bvh_internal {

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
/// a wide node's free slots costs no visit (so that the walls of a room do not share one leaf
/// whose box is the whole room, tested by every ray). A greedy collapse (open the largest inner
/// child until eight) leaves many more slots empty.
class Collapser {
public:
    Collapser(const BvhNode* bin, size_t count, const BvhBuildOptions& opt,
              std::vector<BvhWideNode>& wide)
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
    static_assert(sizeof(Plan) == 44,
                  "RenderScene::estimate_build_bytes counts 44 bytes per binary node");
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
            tbb::parallel_invoke([&] { plan(b.first, depth + 1); },
                                 [&] { plan(b.first + 1, depth + 1); });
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

void collapse(const BvhNode* binary, size_t count, const BvhBuildOptions& opt,
              std::vector<BvhWideNode>& wide) {
    Collapser(binary, count, opt, wide).run();
}

}  // namespace ntraycer::bvh_internal
