// The group triangle test from transposed vertex rows, included twice by triangle4.h: four lanes
// in SSE (intersect_triangles4_rows) and eight in AVX2 (intersect_triangles8_rows). Both run the
// scalar test's operations in its order on every lane (no FMA, contraction off), so each lane
// computes the scalar test's bits. Parameters (undefined at the end): NT_ROWS_FN (name),
// NT_ROWS_ATTR (function attributes), NT_ROWS_LAMBDA (attributes of its helper lambdas),
// NT_ROWS_W (lanes), NT_V (register type), NT_OP(name) (the intrinsic _mm_name or _mm256_name),
// NT_CMP_EQ/NEQ/LT/LE/GT (the comparisons with SSE's semantics: NEQ is true on NaN, the others
// false).
//
// rows(k, a) is the register of vertex k's axis-a coordinates of the lanes, `live` the mask of
// lanes to test, and fallback() the scalar test of those lanes (taken when an edge function is
// exactly 0). KX, KY, KZ are the axes with_ray_axes gives, or -1, -1, -1 for the ray's axes
// in the cyclic order picked at run time: rows(k, 0), rows(k, 1), rows(k, 2) then give the rows of
// the axes kz + 1, kz + 2, kz (ShearedRay::row_bytes), and the origin is sr.o_cyclic.
template <bool AnyHit, int KX, int KY, int KZ, typename Rows, typename Fallback>
NT_ROWS_ATTR Hit4 NT_ROWS_FN(Rows&& rows, Fallback&& fallback, int live, const ShearedRay& sr,
                             const Ray& ray) {
    Hit4 out;
    constexpr bool kRunTime = KX < 0;
    constexpr int AX = kRunTime ? 0 : KX, AY = kRunTime ? 1 : KY, AZ = kRunTime ? 2 : KZ;
    // The origin in the cyclic order, which compile-time axes follow as well (with_ray_axes).
    const NT_V ox = NT_OP(set1_ps)(sr.o_cyclic[0]), oy = NT_OP(set1_ps)(sr.o_cyclic[1]),
               oz = NT_OP(set1_ps)(sr.o_cyclic[2]);
    const NT_V sx = NT_OP(set1_ps)(sr.sx_cyclic()), sy = NT_OP(set1_ps)(sr.sy_cyclic());
    NT_V X[3], Y[3], Z[3];
    for (int k = 0; k < 3; ++k) {
        // ShearedRay::project: ax - sx * az, ay - sy * az, az.
        const NT_V ax = NT_OP(sub_ps)(rows(k, AX), ox), ay = NT_OP(sub_ps)(rows(k, AY), oy),
                   az = NT_OP(sub_ps)(rows(k, AZ), oz);
        X[k] = NT_OP(sub_ps)(ax, NT_OP(mul_ps)(sx, az));
        Y[k] = NT_OP(sub_ps)(ay, NT_OP(mul_ps)(sy, az));
        Z[k] = az;
    }
    // edge_function(p, q) = p.x * q.y - p.y * q.x; u = e(c, b), v = e(a, c), w = e(b, a).
    auto edge = [&](NT_V px, NT_V py, NT_V qx, NT_V qy) NT_ROWS_LAMBDA {
        return NT_OP(sub_ps)(NT_OP(mul_ps)(px, qy), NT_OP(mul_ps)(py, qx));
    };
    const NT_V u = edge(X[2], Y[2], X[1], Y[1]);
    const NT_V vv = edge(X[0], Y[0], X[2], Y[2]);
    const NT_V w = edge(X[1], Y[1], X[0], Y[0]);
    const NT_V zero = NT_OP(setzero_ps)();
    const int zero_edge =
        NT_OP(movemask_ps)(NT_OP(or_ps)(NT_OP(or_ps)(NT_CMP_EQ(u, zero), NT_CMP_EQ(vv, zero)),
                                        NT_CMP_EQ(w, zero))) &
        live;
    if (zero_edge) return fallback();  // rare: exactly on an edge's line; decided in double
    // The scalar test's sign test (a miss when some edge function is < 0 and another > 0) from
    // the sign bits: with no edge function 0 (handled above), that is the three signs differing.
    // A NaN edge function (which compares neither < 0 nor > 0, so the scalar test lets it
    // through) may fail here instead, where the scalar test rejects it at det: the same miss.
    const int su = NT_OP(movemask_ps)(u), sv = NT_OP(movemask_ps)(vv), sw = NT_OP(movemask_ps)(w);
    int mask = ~((su ^ sv) | (su ^ sw)) & live;
    // No early return here or after det's test: whether some lane passes the edges is a coin
    // toss on incoherent rays, and most lanes that do fail on t's sign below, where the early
    // return is then predictable.
    const NT_V det = NT_OP(add_ps)(NT_OP(add_ps)(u, vv), w);
    // det != 0 and finite: |det| < inf (false for NaN).
    const NT_V absdet = NT_OP(andnot_ps)(NT_OP(set1_ps)(-0.f), det);
    mask &= NT_OP(movemask_ps)(
        NT_OP(and_ps)(NT_CMP_NEQ(det, zero), NT_CMP_LT(absdet, NT_OP(set1_ps)(kInfinity))));
    const NT_V tt =
        NT_OP(mul_ps)(NT_OP(set1_ps)(sr.sz()),
                      NT_OP(add_ps)(NT_OP(add_ps)(NT_OP(mul_ps)(u, Z[0]), NT_OP(mul_ps)(vv, Z[1])),
                                    NT_OP(mul_ps)(w, Z[2])));
    // t = tt / det comes out > 0 only where tt and det have the same sign, and only a t > 0
    // can pass the error bound's test below (t > err, with err >= 0 or NaN), so lanes whose
    // signs differ are dropped before the division: the same lanes pass. (For rays leaving a
    // surface, most group tests that get this far fail on t < 0: their own triangle, behind
    // the origin.)
    mask &= ~NT_OP(movemask_ps)(NT_OP(xor_ps)(tt, det));
    if (!mask) return out;
    const NT_V inv = NT_OP(div_ps)(NT_OP(set1_ps)(1.f), det);
    const NT_V t = NT_OP(mul_ps)(tt, inv);
    mask &= NT_OP(movemask_ps)(NT_OP(and_ps)(NT_CMP_GT(t, NT_OP(set1_ps)(ray.tmin)),
                                             NT_CMP_LE(t, NT_OP(set1_ps)(ray.tmax))));
    if (!mask) return out;
    {  // watertight_t_error, the same operations in the same order per lane
        const NT_V sign = NT_OP(set1_ps)(-0.f);
        auto abs = [&](NT_V x) NT_ROWS_LAMBDA { return NT_OP(andnot_ps)(sign, x); };
        auto max3 = [&](NT_V a, NT_V b, NT_V c) NT_ROWS_LAMBDA {
            return NT_OP(max_ps)(NT_OP(max_ps)(abs(a), abs(b)), abs(c));
        };
        const NT_V g2 = NT_OP(set1_ps)(gamma_bound(2)), g3 = NT_OP(set1_ps)(gamma_bound(3)),
                   g5 = NT_OP(set1_ps)(gamma_bound(5));
        NT_V mx = max3(X[0], X[1], X[2]), my = max3(Y[0], Y[1], Y[2]);
        // The bound is not symmetric in x and y (its products and sums round in a given
        // order): computed with the ray's own x and y, as the scalar test does.
        if (sr.swapped) std::swap(mx, my);
        const NT_V mz = NT_OP(mul_ps)(max3(Z[0], Z[1], Z[2]), abs(NT_OP(set1_ps)(sr.sz())));
        const NT_V me = max3(u, vv, w);
        const NT_V dz = NT_OP(mul_ps)(g3, mz);
        const NT_V dx = NT_OP(mul_ps)(g5, NT_OP(add_ps)(mx, mz)),
                   dy = NT_OP(mul_ps)(g5, NT_OP(add_ps)(my, mz));
        const NT_V de = NT_OP(mul_ps)(
            NT_OP(set1_ps)(2.f),
            NT_OP(add_ps)(
                NT_OP(add_ps)(NT_OP(mul_ps)(NT_OP(mul_ps)(g2, mx), my), NT_OP(mul_ps)(dy, mx)),
                NT_OP(mul_ps)(dx, my)));
        const NT_V err = NT_OP(mul_ps)(
            NT_OP(mul_ps)(NT_OP(set1_ps)(3.f),
                          NT_OP(add_ps)(NT_OP(add_ps)(NT_OP(mul_ps)(NT_OP(mul_ps)(g3, me), mz),
                                                      NT_OP(mul_ps)(de, mz)),
                                        NT_OP(mul_ps)(dz, me))),
            abs(inv));
        mask &= NT_OP(movemask_ps)(NT_CMP_GT(t, err));
        if (!mask) return out;
    }
    alignas(32) float ts[NT_ROWS_W], b1s[NT_ROWS_W], b2s[NT_ROWS_W];
    NT_OP(store_ps)(ts, t);
    NT_OP(store_ps)(b1s, NT_OP(mul_ps)(vv, inv));
    NT_OP(store_ps)(b2s, NT_OP(mul_ps)(w, inv));
    // The closest lane, the later one of equal distances (as the scalar loop's `t <= tmax`
    // takes it); with AnyHit the first. Eight lanes (leaves of five to eight triangles, the
    // large-scene tree's): from the mask's set bits, a data dependency; a loop over every lane
    // testing its bit would mispredict at the hit's lane, a coin toss among eight. Four lanes
    // (the small-scene leaves of one to four): the loop, whose predicted lane lets the caller's
    // shading start before the test's last steps are done.
#if NT_ROWS_W == 8
    int best = __builtin_ctz(unsigned(mask));
    if constexpr (!AnyHit)
        for (int m = mask & (mask - 1); m; m &= m - 1) {
            const int l = __builtin_ctz(unsigned(m));
            if (ts[l] <= ts[best]) best = l;
        }
    return Hit4{best, ts[best], b1s[best], b2s[best]};
#else
    for (int l = 0; l < NT_ROWS_W; ++l) {
        if (!((mask >> l) & 1)) continue;
        if (out.lane < 0 || ts[l] <= out.t) out = {l, ts[l], b1s[l], b2s[l]};
        if constexpr (AnyHit) return out;
    }
    return out;
#endif
}

#undef NT_ROWS_FN
#undef NT_ROWS_ATTR
#undef NT_ROWS_LAMBDA
#undef NT_ROWS_W
#undef NT_V
#undef NT_OP
#undef NT_CMP_EQ
#undef NT_CMP_NEQ
#undef NT_CMP_LT
#undef NT_CMP_LE
#undef NT_CMP_GT
