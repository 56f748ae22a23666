#!/usr/bin/env python3
"""The choice × claim table of docs/batting-study-archive.md §8 from the runs of screen.sh: for every run
under results/studies/batting/screen/, each claim's verdict with its difference and unadjusted 95 %
interval, read from the run's claims.csv (Holm verdicts as the run gives them).

    studies/batting/screen_table.py [results/studies/batting/screen]
"""
import csv
import os
import sys

#: The claims, in the order of the table's columns: (claim prefix, comparison) → column title.
COLUMNS = [
    ("AL comparable", None, "AL vs held-out best"),
    ("AL against each", "AL - k=2 @", "AL − k=2 (Holm)"),
    ("AL against each", "AL - k=3 @", "AL − k=3 (Holm)"),
    ("k=2 is the best", "k=2 - k=3 @", "k=2 − k=3 (Holm)"),
]


def cell(rows, prefix, comparison):
    for r in rows:
        if r["claim"].startswith(prefix) and (comparison is None or r["comparison"].startswith(comparison)):
            return f'{float(r["mean"]):+.2f} [{float(r["ci_low"]):+.2f}, {float(r["ci_high"]):+.2f}] {r["verdict"]}'
    return "–"


def rises(rows):
    verdicts = {r["verdict"] for r in rows if r["claim"] == "curves rise"}
    return "holds" if verdicts == {"holds"} else "/".join(sorted(verdicts))


def levels(rows):
    return ", ".join(f'{r["comparison"].split("@")[0]} {float(r["mean"]):.1f} {r["verdict"]}'
                     for r in rows if r["claim"].startswith("final level"))


def main(root):
    print("| run | curves rise | " + " | ".join(c[2] for c in COLUMNS) + " | final levels in 30–90 |")
    print("|---|---|" + "---|" * len(COLUMNS) + "---|")
    for name in sorted(os.listdir(root), key=lambda n: (n != "default", n)):
        path = os.path.join(root, name, "claims.csv")
        if not os.path.exists(path):
            continue
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
        cells = [cell(rows, prefix, comparison) for prefix, comparison, _ in COLUMNS]
        print(f"| `{name}` | {rises(rows)} | " + " | ".join(cells) + f" | {levels(rows)} |")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "results/studies/batting/screen")
