#!/usr/bin/env python3
"""Raises the precision of the double-double J (docs/j-accuracy.md, section 2.3).

For draws that `j-accuracy --dump` wrote (DIR/dump/<task>/<stem>.bin and .txt), recomputes J of
every candidate at every cut-off with mpmath at two working precisions, by a route independent of
the Rust tool: the symmetric eigendecomposition of the normal matrix Z^T Z (Z = W^1/2 X, formed in
the working precision; at 50 and more digits its squared condition number, about 1e27, costs
nothing that matters here), sigma = sqrt(lambda), the same cut-off rule (sigma > c * sigma_max *
(rows + B) * 2^-52), and J = (1/n_u) tr(S_U^T S_U P X^T W^2 X P) with P = V_r Lambda_r^-1 V_r^T,
the minimum-norm (Z^T Z)^+ on the kept directions, summed in the eigenbasis. The tail of the
eigenvalues is known to about 10^-digits * lambda_max, so J to about 10^(27 - digits) on the
batting designs; the two precisions show it. Prints, per candidate and cut-off, the kept rank of
each precision and of the double-double path, and the relative differences
|J_dd - J_hi| / J_hi and |J_lo - J_hi| / J_hi.

    python3 studies/j-accuracy/check_mpmath.py /tmp/j-accuracy/dump/batting/s1-t000-l1-r0 ...

Needs mpmath (gmpy2 makes it faster). A 240 x 110 batting candidate takes minutes per precision.
"""

import struct
import sys
import time

import mpmath
from mpmath import mp, mpf

EPS = mpf(2) ** -52
PRECISIONS = (50, 80)  # decimal digits


def read_blocks(stem):
    with open(stem + ".bin", "rb") as f:
        data = f.read()
    (count,) = struct.unpack_from("<Q", data, 0)
    off = 8
    blocks = []
    for _ in range(count):
        rows, cols = struct.unpack_from("<QQ", data, off)
        off += 16
        x = struct.unpack_from("<%dd" % (rows * cols), data, off)
        off += 8 * rows * cols
        w = struct.unpack_from("<%dd" % rows, data, off)
        off += 8 * rows
        # column-major: x[i + rows * j]
        blocks.append((rows, cols, x, w))
    return blocks


def read_dd(stem):
    out = {}
    with open(stem + ".txt") as f:
        next(f)
        for line in f:
            k, cutoff, rank, hi, lo, norm, trace = line.strip().split(",")
            out[(int(k), float(cutoff))] = (int(rank), float(hi), float(lo), float(norm), float(trace))
    return out


def gram(rows, cols, x, w, power):
    """X^T W^power X (power 1 or 2) in the working precision."""
    g = mpmath.zeros(cols, cols)
    ws = [mpf(wi) ** power for wi in w]
    colv = [[mpf(x[i + rows * j]) for i in range(rows)] for j in range(cols)]
    wcol = [[c[i] * ws[i] for i in range(rows)] for c in colv]
    for a in range(cols):
        for b in range(a, cols):
            s = mpmath.fdot(wcol[a], colv[b])
            g[a, b] = s
            g[b, a] = s
    return g


def j_values(blocks, k, cutoffs, digits):
    """J of candidate k at every cut-off: with Z^T Z = V Lambda V^T, Y = V^T (n_u U) V and
    H = V^T X^T W^2 X V, J = (1/n_u) sum over kept i, j of Y_ij H_ij / (lambda_i lambda_j)."""
    mp.dps = digits
    rows, cols, x, w = blocks[k]
    n_u = sum(b[0] for b in blocks)
    u = mpmath.zeros(cols, cols)
    for b in blocks:
        u += gram(b[0], b[1], b[2], b[3], 1)
    lam, v = mpmath.eigsy(gram(rows, cols, x, w, 1))
    y = v.T * u * v
    h = v.T * gram(rows, cols, x, w, 2) * v
    order = sorted(range(cols), key=lambda i: -lam[i])
    sigma = [mpmath.sqrt(max(lam[i], mpf(0))) for i in order]
    out = {}
    for c in cutoffs:
        tol = mpf(c) * sigma[0] * (rows + cols) * EPS
        kept = [order[i] for i in range(cols) if sigma[i] > tol]
        j = mpmath.fsum(y[i, jj] * h[i, jj] / (lam[i] * lam[jj]) for i in kept for jj in kept) / n_u
        out[c] = (len(kept), j)
    return out


def main(stems):
    worst = 0.0
    for stem in stems:
        blocks = read_blocks(stem)
        dd = read_dd(stem)
        cutoffs = sorted({c for (_, c) in dd})
        for k in range(len(blocks)):
            t0 = time.time()
            res = {d: j_values(blocks, k, cutoffs, d) for d in PRECISIONS}
            mp.dps = PRECISIONS[-1]
            for c in cutoffs:
                rank_dd, hi, lo, norm, trace = dd[(k, c)]
                (r_lo, j_lo), (r_hi, j_hi) = res[PRECISIONS[0]][c], res[PRECISIONS[1]][c]
                j_dd = mpf(hi) + mpf(lo)
                e_dd = abs(j_dd - j_hi) / j_hi
                e_lo = abs(j_lo - j_hi) / j_hi
                e_norm = abs(mpf(norm) - j_hi) / j_hi
                worst = max(worst, float(e_dd))
                print(
                    "%s k=%d cutoff=%g ranks dd/%d/%d digits: %d/%d/%d  |J_dd-J_%d|/J = %.2e  |J_%d-J_%d|/J = %.2e  "
                    "(f64 norm form: %.2e)"
                    % (stem.split("/")[-1], k + 1, c, PRECISIONS[0], PRECISIONS[1], rank_dd, r_lo, r_hi,
                       PRECISIONS[1], float(e_dd), PRECISIONS[0], PRECISIONS[1], float(e_lo), float(e_norm)),
                    flush=True,
                )
            print("  (%.0f s)" % (time.time() - t0), flush=True)
    print("largest |J_dd - J_%d| / J: %.2e" % (PRECISIONS[1], worst))


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
