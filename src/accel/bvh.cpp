#include "ntraycer/accel/bvh.h"

#include <algorithm>
#include <functional>

#include "bvh_internal.h"
#include "ntraycer/core/error.h"

namespace ntraycer {

Bvh Bvh::build(std::span<const Aabb> boxes, const BvhBuildOptions& opt) {
    NT_CHECK(boxes.size() < (1ull << 31));
    Bvh bvh;
    size_t count = 0;
    std::unique_ptr<BvhNode[]> bin = bvh_internal::build_binary(boxes, opt, bvh.order, count);
    bvh.binary_nodes = count;
    if (!boxes.empty()) bvh_internal::collapse(bin.get(), count, opt, bvh.wide);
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
    if (!std::is_sorted(out.begin(), out.end(), by_first))
        std::sort(out.begin(), out.end(), by_first);
    return out;
}

}  // namespace ntraycer
