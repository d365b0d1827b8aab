#pragma once
// Definitions of Bvh's traversal (bvh.h): one body, templated on the instruction-set tag, and
// the per-instruction-set box test of a wide node. Included by bvh.h only.
//
// The body is always inlined into Bvh::traverse_sse (the baseline, x86-64-v2) or
// Bvh::traverse_avx2 (compiled for AVX2 and flattened), so it becomes that instruction set's
// code there. The only part written per instruction set is the box test, NodeBoxTest<Isa>,
// which exchanges no vector value with its caller (it is built from the ray and returns a
// mask), so the AVX2 one can be an ordinary AVX2 function that the flattened traversal
// inlines. The two compute the same bits: the same IEEE operations per lane, no contraction
// (-ffp-contract=off).

namespace ntraycer {

/// The slab test of a wide node's eight child boxes against one ray, for instruction set Isa:
/// the mask of the children the ray meets within [tmin, tmax] and their entry distances.
/// Slab distances are (o - plane) * -(1 / d), widened at the far end by kBoxWiden, so a box the
/// ray meets is never missed, wherever the ray starts (the form plane * (1 / d) - o / d loses the
/// distance to cancellation far from the world origin). The min / max operand order makes a NaN
/// (0 * inf: the origin on a slab plane of a zero direction component) leave its bound
/// unchanged: min and max return their second operand on NaN (RayBoxData).
template <typename Isa>
struct NodeBoxTest;

/// The baseline: the eight boxes as two SSE halves.
template <>
struct NodeBoxTest<SimdSse> {
    __m128 nix, niy, niz, ox, oy, oz, tmin, widen;
    NT_ALWAYS_INLINE NodeBoxTest(const RayBoxData& rb, float t0)
        : nix(_mm_set1_ps(rb.neg_inv_d[0])),
          niy(_mm_set1_ps(rb.neg_inv_d[1])),
          niz(_mm_set1_ps(rb.neg_inv_d[2])),
          ox(_mm_set1_ps(rb.o.x)),
          oy(_mm_set1_ps(rb.o.y)),
          oz(_mm_set1_ps(rb.o.z)),
          tmin(_mm_set1_ps(t0)),
          widen(_mm_set1_ps(kBoxWiden)) {}
    /// The mask of the children met before tmax_f; d[c] receives child c's entry distance.
    NT_ALWAYS_INLINE int operator()(const BvhWideNode& n, float tmax_f, float* d) const {
        const __m128 tmax = _mm_set1_ps(tmax_f);
        int mask = 0;
        for (int h = 0; h < kBvhWidth; h += 4) {
            __m128 x0 = _mm_mul_ps(_mm_sub_ps(ox, _mm_load_ps(n.lo_x + h)), nix);
            __m128 x1 = _mm_mul_ps(_mm_sub_ps(ox, _mm_load_ps(n.hi_x + h)), nix);
            __m128 y0 = _mm_mul_ps(_mm_sub_ps(oy, _mm_load_ps(n.lo_y + h)), niy);
            __m128 y1 = _mm_mul_ps(_mm_sub_ps(oy, _mm_load_ps(n.hi_y + h)), niy);
            __m128 z0 = _mm_mul_ps(_mm_sub_ps(oz, _mm_load_ps(n.lo_z + h)), niz);
            __m128 z1 = _mm_mul_ps(_mm_sub_ps(oz, _mm_load_ps(n.hi_z + h)), niz);
            __m128 enter =
                _mm_max_ps(_mm_min_ps(z0, z1),
                           _mm_max_ps(_mm_min_ps(y0, y1), _mm_max_ps(_mm_min_ps(x0, x1), tmin)));
            __m128 exit =
                _mm_min_ps(_mm_max_ps(z1, z0),
                           _mm_min_ps(_mm_max_ps(y1, y0), _mm_min_ps(_mm_max_ps(x1, x0), tmax)));
            mask |= _mm_movemask_ps(_mm_cmple_ps(enter, _mm_mul_ps(exit, widen))) << h;
            _mm_store_ps(d + h, enter);
        }
        return mask;
    }
};

/// AVX2: one 256-bit slab test, the same operations per lane.
template <>
struct NodeBoxTest<SimdAvx2> {
    __m256 nix, niy, niz, ox, oy, oz, tmin, widen;
    NT_TARGET_AVX2 NodeBoxTest(const RayBoxData& rb, float t0)
        : nix(_mm256_set1_ps(rb.neg_inv_d[0])),
          niy(_mm256_set1_ps(rb.neg_inv_d[1])),
          niz(_mm256_set1_ps(rb.neg_inv_d[2])),
          ox(_mm256_set1_ps(rb.o.x)),
          oy(_mm256_set1_ps(rb.o.y)),
          oz(_mm256_set1_ps(rb.o.z)),
          tmin(_mm256_set1_ps(t0)),
          widen(_mm256_set1_ps(kBoxWiden)) {}
    /// The mask of the children met before tmax_f; d[c] receives child c's entry distance.
    NT_TARGET_AVX2 int operator()(const BvhWideNode& n, float tmax_f, float* d) const {
        const __m256 tmax = _mm256_set1_ps(tmax_f);
        const __m256 x0 = _mm256_mul_ps(_mm256_sub_ps(ox, _mm256_load_ps(n.lo_x)), nix);
        const __m256 x1 = _mm256_mul_ps(_mm256_sub_ps(ox, _mm256_load_ps(n.hi_x)), nix);
        const __m256 y0 = _mm256_mul_ps(_mm256_sub_ps(oy, _mm256_load_ps(n.lo_y)), niy);
        const __m256 y1 = _mm256_mul_ps(_mm256_sub_ps(oy, _mm256_load_ps(n.hi_y)), niy);
        const __m256 z0 = _mm256_mul_ps(_mm256_sub_ps(oz, _mm256_load_ps(n.lo_z)), niz);
        const __m256 z1 = _mm256_mul_ps(_mm256_sub_ps(oz, _mm256_load_ps(n.hi_z)), niz);
        const __m256 enter = _mm256_max_ps(
            _mm256_min_ps(z0, z1),
            _mm256_max_ps(_mm256_min_ps(y0, y1), _mm256_max_ps(_mm256_min_ps(x0, x1), tmin)));
        const __m256 exit = _mm256_min_ps(
            _mm256_max_ps(z1, z0),
            _mm256_min_ps(_mm256_max_ps(y1, y0), _mm256_min_ps(_mm256_max_ps(x1, x0), tmax)));
        _mm256_store_ps(d, enter);
        return _mm256_movemask_ps(_mm256_cmp_ps(enter, _mm256_mul_ps(exit, widen), _CMP_LE_OQ));
    }
};

template <typename Isa, bool AnyHit, typename LeafFn>
NT_ALWAYS_INLINE inline bool Bvh::traverse_body(Ray& ray, LeafFn& leaf) const {
    if (wide.empty()) return false;
    const NodeBoxTest<Isa> box_test(RayBoxData(ray), ray.tmin);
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
    // Pushes a hit child that is not visited next (no prefetch: the switch below already starts
    // the next node's loads early).
    auto push = [&](const Entry& e) NT_ALWAYS_INLINE { stack[sp++] = e; };
    // The box tests' far limit: the ray's tmax, at most kBoxFar, so that an unused slot is
    // never hit (bvh.h), updated where a leaf shrinks tmax.
    float box_tmax = std::min(ray.tmax, kBoxFar);
    uint32_t cur = 0;
    for (;;) {
        const BvhWideNode& n = wide[cur];
        alignas(32) float d[kBvhWidth];
        const int mask = box_test(n, box_tmax, d);
        // The child visited next, as two scalars (as an Entry, GCC kept it packed in a
        // vector register and spent three instructions per node packing and unpacking it).
        uint32_t next_child = 0, next_count;
        const int rest = mask & (mask - 1);
        // Slot c's child becomes the one visited next, through a switch on c instead of
        // loads at an index computed from c. With the index, the next node's address waited
        // on the box test's distances and mask (a data dependency); through the switch it
        // is one of eight fixed loads, which the core starts as soon as it predicts the
        // jump, on the node's fourth cache line already there, so the next node's box test
        // can begin before this one's is finished.
        static_assert(kBvhWidth == 8, "take() names eight slots");
        auto take = [&](int c) NT_ALWAYS_INLINE {
            switch (c) {
                case 0:
                    next_child = n.child[0];
                    next_count = n.count[0];
                    break;
                case 1:
                    next_child = n.child[1];
                    next_count = n.count[1];
                    break;
                case 2:
                    next_child = n.child[2];
                    next_count = n.count[2];
                    break;
                case 3:
                    next_child = n.child[3];
                    next_count = n.count[3];
                    break;
                case 4:
                    next_child = n.child[4];
                    next_count = n.count[4];
                    break;
                case 5:
                    next_child = n.child[5];
                    next_count = n.count[5];
                    break;
                case 6:
                    next_child = n.child[6];
                    next_count = n.count[6];
                    break;
                case 7:
                    next_child = n.child[7];
                    next_count = n.count[7];
                    break;
                default:
                    __builtin_unreachable();
            }
        };
        if (mask && !(rest & (rest - 1))) {
            // One or two hit children (the common cases), without the general loop: the
            // same order as sorting them (stable, descending) and popping the nearest.
            // Both cases in one path, without a branch on which it is: with one child,
            // `other` is that child, the entry written is not counted (sp grows by
            // rest != 0), and the exchange leaves c as it is. Whether a node has one hit
            // child or two is a coin toss on incoherent rays, found out only when the box
            // test is done, so a branch on it would often mispredict.
            int c = __builtin_ctz(unsigned(mask));
            int other = rest ? __builtin_ctz(unsigned(rest)) : c;
            if (AnyHit || d[other] <= d[c]) std::swap(c, other);  // visit c1, push c0
            stack[sp] = Entry{n.child[other], n.count[other], d[other]};
            sp += rest != 0;
            take(c);
        } else if (const int nhit = __builtin_popcount(unsigned(mask)); nhit >= 3 && nhit <= 4) {
            // Three or four hit children: a stable sorting network (bubble sort's
            // compare-exchanges of neighbours: the insertion sort's order below, descending
            // distance) without branches, the order being what incoherent rays mispredict
            // there (1M incoherent rays: 0.46 and 0.15 such node visits per ray; the
            // network for five and six as well gained nothing). Any-hit rays take the same
            // unrolled path in slot order, as the general path below gives them.
            auto sorted = [&]<int K>() NT_ALWAYS_INLINE {
                unsigned sl[K];
                __m128 e[K];
                int m = mask;
                for (int i = 0; i < K; ++i, m &= m - 1) {
                    sl[i] = unsigned(__builtin_ctz(unsigned(m)));
                    e[i] = _mm_load_ss(d + sl[i]);
                }
                // Neighbours a, a + 1 exchanged where a + 1 is farther: equal ones stay.
                auto cswap = [&](int a) NT_ALWAYS_INLINE {
                    const unsigned swap =
                        (sl[a] ^ sl[a + 1]) & (0u - unsigned(_mm_comigt_ss(e[a + 1], e[a])));
                    sl[a] ^= swap;
                    sl[a + 1] ^= swap;
                    const __m128 hi = _mm_max_ss(e[a + 1], e[a]), lo = _mm_min_ss(e[a], e[a + 1]);
                    e[a] = hi;
                    e[a + 1] = lo;
                };
                if constexpr (!AnyHit)  // any-hit rays take the children in slot order
                    for (int pass = K - 1; pass > 0; --pass)
                        for (int a = 0; a < pass; ++a) cswap(a);
                for (int i = 0; i + 1 < K; ++i)
                    push(Entry{n.child[sl[i]], n.count[sl[i]], d[sl[i]]});
                take(int(sl[K - 1]));
            };
            if (nhit == 3)
                sorted.template operator()<3>();
            else
                sorted.template operator()<4>();
        } else if (mask) {
            Entry hits[kBvhWidth];
            int k = 0;
            for (int m = mask; m; m &= m - 1) {
                const int c = __builtin_ctz(unsigned(m));
                hits[k++] = {n.child[c], n.count[c], d[c]};
            }
            if constexpr (!AnyHit)           // any-hit rays take the children in any order
                for (int a = 1; a < k; ++a)  // insertion sort, descending distance (stable)
                    for (int b = a; b > 0 && hits[b].dist > hits[b - 1].dist; --b)
                        std::swap(hits[b], hits[b - 1]);
            for (int c = 0; c + 1 < k; ++c) push(hits[c]);
            next_child = hits[k - 1].child;
            next_count = hits[k - 1].count;
        } else {
            next_count = BvhWideNode::kEmpty;  // nothing hit here: pop
        }
        // Leaves are tested as they come; the loop continues at the next inner node.
        for (;;) {
            if (next_count == 0) break;
            if (next_count != BvhWideNode::kEmpty) {
                if (call_leaf<Isa>(leaf, next_child, next_child + next_count, ray)) {
                    found = true;
                    box_tmax = std::min(ray.tmax, kBoxFar);
                    if constexpr (AnyHit) return true;
                }
            }
            do {
                if (sp == 0) return found;
                --sp;
            } while (stack[sp].dist > ray.tmax * kBoxWiden);  // farther than the closest hit so far
            // (widened as in the box test: an entry distance rounded up past the closest
            // hit may still hold a hit at its distance)
            next_child = stack[sp].child;
            next_count = stack[sp].count;
        }
        cur = next_child;
    }
    return found;
}

}  // namespace ntraycer
