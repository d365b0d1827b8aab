// The body of Bvh's traversal, included twice inside class Bvh (bvh.h): once for the baseline
// (x86-64-v2: the eight boxes as two SSE halves) and once as an AVX2 function (one 256-bit slab
// test) that Bvh::traverse picks at run time on CPUs that have it. The two compute the same bits:
// the same IEEE operations per lane, no contraction (-ffp-contract=off). Parameters (undefined at
// the end): NT_TRAVERSE_FN (name), NT_TRAVERSE_ATTR (function attribute), NT_TRAVERSE_AVX (0, 1),
// NT_TRAVERSE_ISA (the instruction-set tag passed to a leaf callback that takes one).
    template <bool AnyHit, typename LeafFn>
    NT_TRAVERSE_ATTR bool NT_TRAVERSE_FN(Ray& ray, LeafFn&& leaf) const {
        if (wide.empty()) return false;
        RayBoxData rb(ray);
        // Slab distances (o - plane) * -(1 / d), widened at the far end by kBoxWiden: a box the
        // ray meets is never missed, wherever the ray starts (the form plane * (1 / d) - o / d
        // loses the distance to cancellation far from the world origin: in test_accel.cpp's
        // soup moved 1e6 away, 133 of 10,000 rays missed their closest hit with it).
#if NT_TRAVERSE_AVX
        const __m256 nix8 = _mm256_set1_ps(rb.neg_inv_d[0]), niy8 = _mm256_set1_ps(rb.neg_inv_d[1]),
                     niz8 = _mm256_set1_ps(rb.neg_inv_d[2]);
        const __m256 ox8 = _mm256_set1_ps(rb.o.x), oy8 = _mm256_set1_ps(rb.o.y), oz8 = _mm256_set1_ps(rb.o.z);
        const __m256 tmin8 = _mm256_set1_ps(ray.tmin), widen8 = _mm256_set1_ps(kBoxWiden);
#else
        const __m128 nix = _mm_set1_ps(rb.neg_inv_d[0]), niy = _mm_set1_ps(rb.neg_inv_d[1]),
                     niz = _mm_set1_ps(rb.neg_inv_d[2]);
        const __m128 ox = _mm_set1_ps(rb.o.x), oy = _mm_set1_ps(rb.o.y), oz = _mm_set1_ps(rb.o.z);
        const __m128 tmin = _mm_set1_ps(ray.tmin);
        const __m128 widen = _mm_set1_ps(kBoxWiden);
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
        // Pushes a hit child that is not visited next. (Pushed inner nodes were prefetched until
        // 2026-12-23; with the switch below and one path for one or two children, dropping the
        // prefetch was 1 % faster on the bench's 1M and 100k meshes, the same on 4M, and renders
        // within 0.5 %: docs/performance-log.md.)
        auto push = [&](const Entry& e) __attribute__((always_inline)) { stack[sp++] = e; };
        // The box tests' far limit: the ray's tmax, at most kBoxFar, so that an unused slot is
        // never hit (bvh.h), updated where a leaf shrinks tmax. Bench, pinned, one thread,
        // against no limit: 1M incoherent closest hit 5.26 -> 5.42 Mrays/s, any hit 5.95 ->
        // 6.22 (a ray whose direction components are all positive, an eighth of them, met
        // every unused slot until its first hit); per-ray results identical.
        float box_tmax = std::min(ray.tmax, kBoxFar);
        uint32_t cur = 0;
        for (;;) {
            const BvhWideNode& n = wide[cur];
            alignas(32) float d[kBvhWidth];
            int mask;
#if NT_TRAVERSE_AVX
            {
                const __m256 tmax8 = _mm256_set1_ps(box_tmax);
                const __m256 x0 = _mm256_mul_ps(_mm256_sub_ps(ox8, _mm256_load_ps(n.lo_x)), nix8);
                const __m256 x1 = _mm256_mul_ps(_mm256_sub_ps(ox8, _mm256_load_ps(n.hi_x)), nix8);
                const __m256 y0 = _mm256_mul_ps(_mm256_sub_ps(oy8, _mm256_load_ps(n.lo_y)), niy8);
                const __m256 y1 = _mm256_mul_ps(_mm256_sub_ps(oy8, _mm256_load_ps(n.hi_y)), niy8);
                const __m256 z0 = _mm256_mul_ps(_mm256_sub_ps(oz8, _mm256_load_ps(n.lo_z)), niz8);
                const __m256 z1 = _mm256_mul_ps(_mm256_sub_ps(oz8, _mm256_load_ps(n.hi_z)), niz8);
                const __m256 enter = _mm256_max_ps(_mm256_min_ps(z0, z1),
                                          _mm256_max_ps(_mm256_min_ps(y0, y1),
                                                     _mm256_max_ps(_mm256_min_ps(x0, x1), tmin8)));
                const __m256 exit = _mm256_min_ps(_mm256_max_ps(z1, z0),
                                         _mm256_min_ps(_mm256_max_ps(y1, y0),
                                                    _mm256_min_ps(_mm256_max_ps(x1, x0), tmax8)));
                mask = _mm256_movemask_ps(_mm256_cmp_ps(enter, _mm256_mul_ps(exit, widen8), _CMP_LE_OQ));
                _mm256_store_ps(d, enter);
            }
#else
            const __m128 tmax = _mm_set1_ps(box_tmax);
            mask = 0;
            for (int h = 0; h < kBvhWidth; h += 4) {  // two SSE halves
                // Slabs; the min / max operand order (the AVX2 test's as well) makes a NaN (0 *
                // inf: the origin on a slab plane of a zero direction component) leave its bound
                // unchanged: _mm_max_ps / _mm_min_ps return the second operand on NaN (RayBoxData).
                __m128 x0 = _mm_mul_ps(_mm_sub_ps(ox, _mm_load_ps(n.lo_x + h)), nix);
                __m128 x1 = _mm_mul_ps(_mm_sub_ps(ox, _mm_load_ps(n.hi_x + h)), nix);
                __m128 y0 = _mm_mul_ps(_mm_sub_ps(oy, _mm_load_ps(n.lo_y + h)), niy);
                __m128 y1 = _mm_mul_ps(_mm_sub_ps(oy, _mm_load_ps(n.hi_y + h)), niy);
                __m128 z0 = _mm_mul_ps(_mm_sub_ps(oz, _mm_load_ps(n.lo_z + h)), niz);
                __m128 z1 = _mm_mul_ps(_mm_sub_ps(oz, _mm_load_ps(n.hi_z + h)), niz);
                __m128 enter = _mm_max_ps(_mm_min_ps(z0, z1),
                                          _mm_max_ps(_mm_min_ps(y0, y1),
                                                     _mm_max_ps(_mm_min_ps(x0, x1), tmin)));
                __m128 exit = _mm_min_ps(_mm_max_ps(z1, z0),
                                         _mm_min_ps(_mm_max_ps(y1, y0),
                                                    _mm_min_ps(_mm_max_ps(x1, x0), tmax)));
                mask |= _mm_movemask_ps(_mm_cmple_ps(enter, _mm_mul_ps(exit, widen))) << h;
                _mm_store_ps(d + h, enter);
            }
#endif
            // The child visited next, as two scalars (as an Entry, GCC kept it packed in a
            // vector register and spent three instructions per node packing and unpacking it).
            uint32_t next_child = 0, next_count;
            const int rest = mask & (mask - 1);
            // Slot c's child becomes the one visited next, through a switch on c instead of
            // loads at an index computed from c. With the index, the next node's address waited
            // on the box test's distances and mask (a data dependency); through the switch it
            // is one of eight fixed loads, which the core starts as soon as it predicts the
            // jump, on the node's fourth cache line already there, so the next node's box test
            // can begin before this one's is finished. Per-ray results are the same. The bench,
            // one thread, pinned, against the index form: 1M primary rays closest hit 1.21x,
            // any hit 1.27x; incoherent rays closest hit 1.00x, any hit 1.05x (README).
            static_assert(kBvhWidth == 8, "take() names eight slots");
            auto take = [&](int c) __attribute__((always_inline)) {
                switch (c) {
#define NT_TAKE(k)                 \
    case k:                        \
        next_child = n.child[k];   \
        next_count = n.count[k];   \
        break;
                    NT_TAKE(0) NT_TAKE(1) NT_TAKE(2) NT_TAKE(3) NT_TAKE(4) NT_TAKE(5) NT_TAKE(6) NT_TAKE(7)
#undef NT_TAKE
                    default: __builtin_unreachable();
                }
            };
            if (mask && !(rest & (rest - 1))) {
                // One or two hit children (the common cases), without the general loop: the
                // same order as sorting them (stable, descending) and popping the nearest.
                // Both cases in one path, without a branch on which it is: with one child,
                // `other` is that child, the entry written is not counted (sp grows by
                // rest != 0), and the exchange leaves c as it is. Whether a node has one hit
                // child or two is a coin toss on incoherent rays, found out only when the box
                // test is done. (A prefetch of the entry here cost small scenes 0.7-0.9 % and
                // gained nothing on the bench.) Bench, pinned, one thread, against the branch
                // on `rest`: incoherent closest hit 1M 4.80 -> 5.1-5.3 Mrays/s, 100k 4.38 ->
                // 4.70; primary 1 % slower (10.7 -> 10.6); renders: the 1M mesh under the sky
                // 1.030, in the Cornell box 1.018, the Cycles scene 1.007, `imported.json` 1.003.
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
                auto sorted = [&]<int K>() __attribute__((always_inline)) {
                    unsigned sl[K];
                    __m128 e[K];
                    int m = mask;
                    for (int i = 0; i < K; ++i, m &= m - 1) {
                        sl[i] = unsigned(__builtin_ctz(unsigned(m)));
                        e[i] = _mm_load_ss(d + sl[i]);
                    }
                    // Neighbours a, a + 1 exchanged where a + 1 is farther: equal ones stay.
                    auto cswap = [&](int a) __attribute__((always_inline)) {
                        const unsigned swap = (sl[a] ^ sl[a + 1]) & (0u - unsigned(_mm_comigt_ss(e[a + 1], e[a])));
                        sl[a] ^= swap;
                        sl[a + 1] ^= swap;
                        const __m128 hi = _mm_max_ss(e[a + 1], e[a]), lo = _mm_min_ss(e[a], e[a + 1]);
                        e[a] = hi;
                        e[a + 1] = lo;
                    };
                    if constexpr (!AnyHit)  // any-hit rays take the children in slot order
                        for (int pass = K - 1; pass > 0; --pass)
                            for (int a = 0; a < pass; ++a) cswap(a);
                    for (int i = 0; i + 1 < K; ++i) push(Entry{n.child[sl[i]], n.count[sl[i]], d[sl[i]]});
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
                if constexpr (!AnyHit)  // any-hit rays take the children in any order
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
                    if (call_leaf<NT_TRAVERSE_ISA>(leaf, next_child, next_child + next_count, ray)) {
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

#undef NT_TRAVERSE_FN
#undef NT_TRAVERSE_ATTR
#undef NT_TRAVERSE_AVX
#undef NT_TRAVERSE_ISA
