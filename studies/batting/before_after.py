#!/usr/bin/env python3
"""The before/after table of docs/batting-study.md: each claim of a decisive Figure 6 run under the
old criterion (the elementwise trace, `results/studies/batting/decisive-trace/RUN`) and under the
stable J (`results/studies/batting/decisive/RUN`), on the headline measure and on the discounted
one. The archived runs' claims are recomputed first under today's claim rules (`activepi merge`
into a temporary directory), so that both columns follow the same rules.

    studies/batting/before_after.py [RUN...]        (default: every run both folders hold)

Writes results/studies/batting/before-after.csv and prints the table as markdown. Also writes
results/studies/batting/calibration.csv: for every decisive run of both folders, whether it meets
the calibration rule (docs/batting-scene.md §3.2) on each measure.
"""
import csv
import os
import subprocess
import sys
import tempfile

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
STUDY = os.path.join(ROOT, "results", "studies", "batting")
BIN = os.environ.get("ACTIVEPI", os.path.join(ROOT, "target", "release", "activepi"))
#: (file, measure) of the claims of a run.
MEASURES = [("claims.csv", "performance"), ("claims-discounted.csv", "discounted_performance")]


def read(path):
    with open(path, newline="") as f:
        return {(r["claim"], r["comparison"]): r for r in csv.DictReader(f)}


def cell(row):
    if row is None:
        return "–"
    text = f'{float(row["mean"]):+.2f} [{float(row["ci_low"]):+.2f}, {float(row["ci_high"]):+.2f}] {row["verdict"]}'
    if row["verdict"] == "undecided" and row["trials_needed"]:
        text += f' (≈{row["trials_needed"]})'
    return text


def calibration(claims):
    """The calibration rule of docs/batting-scene.md §3.2 on one run's claims: every paper
    strategy's curve rises and its final level lies in the paper's range."""
    rises = [r["verdict"] for (c, _), r in claims.items() if c == "curves rise"]
    levels = [r for (c, _), r in claims.items() if c == "final level in the paper's range"]
    outside = [r["comparison"].split("@")[0] + f' {float(r["mean"]):.1f} {r["verdict"]}'
               for r in levels if r["verdict"] != "holds"]
    meets = all(v == "holds" for v in rises) and not outside
    return "meets" if meets else "fails: " + "; ".join(outside or ["a curve does not rise"])


def main(runs):
    rows, calibrations = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for folder in ("decisive-trace", "decisive"):
            for run in sorted(os.listdir(os.path.join(STUDY, folder))):
                src = os.path.join(STUDY, folder, run)
                if not os.path.exists(os.path.join(src, "claims.csv")):
                    continue
                merged = os.path.join(tmp, folder, run)
                subprocess.run([BIN, "merge", src, "--out", merged, "--force", "--quiet"], check=True)
                trials = next(r for r in read(os.path.join(merged, "claims.csv")).values())["n"]
                calibrations.append({"folder": folder, "run": run, "trials": trials,
                                     **{measure: calibration(read(os.path.join(merged, name)))
                                        for name, measure in MEASURES}})
        for run in runs:
            for name, measure in MEASURES:
                old = read(os.path.join(tmp, "decisive-trace", run, name))
                new = read(os.path.join(STUDY, "decisive", run, name))
                for key in list(new) + [k for k in old if k not in new]:
                    rows.append({"run": run, "measure": measure, "claim": key[0], "comparison": key[1],
                                 "old_j": cell(old.get(key)), "stable_j": cell(new.get(key))})
    with open(os.path.join(STUDY, "calibration.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(calibrations[0]))
        w.writeheader()
        w.writerows(calibrations)
    out = os.path.join(STUDY, "before-after.csv")
    with open(out, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    print("| run | measure | claim | comparison | old J (trace) | stable J |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        print(f'| {r["run"]} | {r["measure"]} | {r["claim"]} | `{r["comparison"]}` | {r["old_j"]} | {r["stable_j"]} |')
    print(f"wrote {out}", file=sys.stderr)


if __name__ == "__main__":
    both = sorted(set(os.listdir(os.path.join(STUDY, "decisive"))) & set(os.listdir(os.path.join(STUDY, "decisive-trace"))))
    main(sys.argv[1:] or [r for r in both if os.path.isdir(os.path.join(STUDY, "decisive", r))])
