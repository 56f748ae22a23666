#!/usr/bin/env python3
"""The before/after table of docs/batting-study.md: each claim of a decisive Figure 6 run under the
old criterion (the elementwise trace, `results/studies/batting/decisive-trace/RUN`) and under the
stable J (`results/studies/batting/decisive/RUN`), on the headline measure and on the discounted
one. The archived runs' claims are recomputed first under today's claim rules (`activepi merge`
into a temporary directory), so that both columns follow the same rules.

    studies/batting/before_after.py [RUN...]        (default: every run both folders hold)

Writes results/studies/batting/before-after.csv and prints the table as markdown. Also writes, for
every decisive run of both folders, results/studies/batting/verdicts.csv (the verdict table of
docs/batting-study.md §1, printed first) and results/studies/batting/calibration.csv (whether the
run meets the calibration rule of docs/batting-scene.md §3.2 on each measure).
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


def find(claims, prefix, comparison=""):
    return next((r for (c, k), r in claims.items() if c.startswith(prefix) and k.startswith(comparison)), None)


def short(row, name=True):
    """`+4.39 [2.29, 6.49] holds (k=3)`: a claim's mean, interval and verdict."""
    if row is None:
        return "–"
    text = f'{float(row["mean"]):+.2f} [{float(row["ci_low"]):.2f}, {float(row["ci_high"]):.2f}] {row["verdict"]}'
    return text + (f' ({row["comparison"].split(" - ")[1].split(" @")[0]})' if name else "")


def verdicts(folder, run, claims):
    """One row of the verdict table of docs/batting-study.md §1."""
    each = [r for (c, _), r in claims.items() if c.startswith("AL against each fixed")]
    return {
        "run": run, "j": "stable" if folder == "decisive" else "trace",
        "trials": next(iter(claims.values()))["n"],
        "al_best_all": short(find(claims, "AL comparable to or better than the best fixed (chosen and tested")),
        "al_best_held_out": short(find(claims, "AL comparable to or better than the best fixed (chosen on even")),
        "al_each_fixed": "; ".join(short(r) for r in each) or "–",
        "al_random_k2_k3": short(find(claims, "AL beats a passive baseline", "AL - random:k=2+k=3"), False),
    }


def main(runs):
    rows, calibrations, table = [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        for folder in ("decisive-trace", "decisive"):
            for run in sorted(os.listdir(os.path.join(STUDY, folder))):
                src = os.path.join(STUDY, folder, run)
                if not os.path.exists(os.path.join(src, "claims.csv")):
                    continue
                merged = os.path.join(tmp, folder, run)
                subprocess.run([BIN, "merge", src, "--out", merged, "--force", "--quiet"], check=True)
                claims = read(os.path.join(merged, "claims.csv"))
                trials = next(iter(claims.values()))["n"]
                table.append(verdicts(folder, run, claims))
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
    for name, records in (("calibration.csv", calibrations), ("verdicts.csv", table)):
        with open(os.path.join(STUDY, name), "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(records[0]))
            w.writeheader()
            w.writerows(records)
    for r in table:
        print(f'| `{r["run"]}` | {r["j"]} | {r["trials"]} | {r["al_best_all"]} | {r["al_best_held_out"]} | '
              f'{r["al_each_fixed"]} | {r["al_random_k2_k3"]} |')
    print()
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
