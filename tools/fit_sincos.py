#!/usr/bin/env python3
"""Minimax coefficients of sincos_quarter (include/ntraycer/core/sampling.h): on |x| <= pi / 4,
sin x = x + x^3 p(x^2) and cos x = 1 - x^2 / 2 + x^4 q(x^2), p and q of degree 2, fitted by
Lawson's iteratively reweighted least squares to the smallest largest relative error, then
rounded to float. Prints the coefficients as C hex floats and the largest error of the float
evaluation (in the header's order of operations) over 2,000,001 points, in ulp.

  python3 tools/fit_sincos.py     (needs numpy: Debian's python3-numpy)
"""
import numpy as np


def lawson(basis, target, scale, iterations=200):
    """Coefficients c minimising max |(basis @ c - target) / scale| (Lawson's algorithm)."""
    w = np.full(len(target), 1.0 / len(target))
    for _ in range(iterations):
        root = np.sqrt(w)
        c, *_ = np.linalg.lstsq(basis * (root / scale)[:, None], target / scale * root, rcond=None)
        err = np.abs((basis @ c - target) / scale)
        w = w * err
        w /= w.sum()
    return c, np.max(np.abs((basis @ c - target) / scale))


def main():
    quarter = np.pi / 4
    x = np.cos(np.linspace(0.0, np.pi / 2, 4001)) * quarter  # dense at the interval's ends
    x = x[x > 1e-4]
    sin_c, sin_rel = lawson(np.stack([x**3, x**5, x**7], 1), np.sin(x) - x, np.sin(x))
    cos_c, cos_rel = lawson(np.stack([x**4, x**6, x**8], 1), np.cos(x) - 1 + x * x / 2, np.cos(x))
    s = [np.float32(v) for v in sin_c]
    c = [np.float32(v) for v in cos_c]
    print(f"relative error in double: sin {sin_rel:.3g}, cos {cos_rel:.3g}")
    print("sin:", ", ".join(float(v).hex() for v in s))
    print("cos:", ", ".join(float(v).hex() for v in c))

    xs = np.linspace(-quarter, quarter, 2000001).astype(np.float32)
    z = xs * xs
    sin_f = xs + (xs * z) * (s[0] + z * (s[1] + z * s[2]))
    cos_f = (np.float32(1) - np.float32(0.5) * z) + (z * z) * (c[0] + z * (c[1] + z * c[2]))
    exact = xs.astype(np.float64)

    def ulps(approx, want):
        spacing = np.spacing(np.abs(want).astype(np.float32)).astype(np.float64)
        return np.abs(approx.astype(np.float64) - want) / spacing

    nonzero = exact != 0
    print(f"float evaluation, largest error: sin {ulps(sin_f[nonzero], np.sin(exact[nonzero])).max():.2f} ulp, "
          f"cos {ulps(cos_f, np.cos(exact)).max():.2f} ulp")


if __name__ == "__main__":
    main()
