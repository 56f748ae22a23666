#!/usr/bin/env python3
"""Paired differences between the grid points of one sweep (docs/batting-study-archive.md §2.3): for every
strategy, the final performance and the rise (iteration 1 to L) at each point minus at point 0,
trial by trial on the shared seeds, with unadjusted 95 % intervals (mean ± 1.96 SE).

    studies/batting/paired_points.py results/studies/batting/decisive/cutoff/trials.csv[.gz]
"""
import csv
import gzip
import math
import sys
from collections import defaultdict


def rows(path):
    opener = gzip.open if path.endswith(".gz") else open
    with opener(path, "rt", newline="") as f:
        yield from csv.DictReader(f)


def interval(values):
    n = len(values)
    mean = sum(values) / n
    se = math.sqrt(sum((v - mean) ** 2 for v in values) / (n - 1) / n)
    return mean, se, mean - 1.96 * se, mean + 1.96 * se, n


def main(path):
    perf = defaultdict(dict)  # (point, strategy, iteration) -> trial -> performance
    last = 0
    for r in rows(path):
        it = int(r["iteration"])
        last = max(last, it)
        perf[(int(r["point"]), r["strategy"], it)][int(r["trial"])] = float(r["performance"])
    points = sorted({p for p, _, _ in perf})
    strategies = list(dict.fromkeys(s for _, s, _ in perf))
    print("point,strategy,measure,mean,se,ci_low,ci_high,n")
    for p in points[1:]:
        for s in strategies:
            for measure in ("final", "rise"):
                def value(point, t):
                    end = perf[(point, s, last)][t]
                    return end if measure == "final" else end - perf[(point, s, 1)][t]
                trials = sorted(set(perf[(p, s, last)]) & set(perf[(points[0], s, last)]))
                diffs = [value(p, t) - value(points[0], t) for t in trials]
                mean, se, lo, hi, n = interval(diffs)
                print(f"{p},{s},{measure},{mean:.3f},{se:.3f},{lo:.3f},{hi:.3f},{n}")


if __name__ == "__main__":
    main(sys.argv[1])
