#!/usr/bin/env python3
"""The table of tools/scripts/bench_native.sh: from OUTDIR/{generic,native}-ROUND.jsonl
(`bspc bench --json` lines, docs/json.md), per scene and ray kind, each structure's
Mrays/s at one thread in the generic and the native build (the median over the
rounds) and native/generic (the median over the rounds of each round's ratio, the
two runs of a round being next to each other in time); then the best of ours, the
best Embree row, and ours over Embree within each build.
Usage: tools/scripts/bench_native_report.py OUTDIR"""
import glob
import json
import os
import re
import statistics
import sys

KINDS = ["eye", "shadow", "reflection", "random"]
BUILDS = ["generic", "native"]


def load(out):
    """runs[build][round] = {scene: {structure: {kind: Mrays/s}}}, and the scene order."""
    runs = {b: {} for b in BUILDS}
    order = []
    for path in sorted(glob.glob(os.path.join(out, "*-*.jsonl"))):
        m = re.match(r"(generic|native)-(\d+)\.jsonl$", os.path.basename(path))
        if not m:
            continue
        scenes = {}
        for line in open(path):
            j = json.loads(line)
            if not j["hits_agree"]:
                print(f"warning: {path}: {j['scene']}: hits disagree", file=sys.stderr)
            if j["scene"] not in order:
                order.append(j["scene"])
            scenes[j["scene"]] = {
                s["name"]: s["mrays_per_s"]["1"] for s in j["structures"] if "1" in s["mrays_per_s"]
            }
        runs[m.group(1)][int(m.group(2))] = scenes
    rounds = sorted(set(runs["generic"]) & set(runs["native"]))
    if not rounds:
        sys.exit(f"{out}: no round with both a generic and a native run")
    return runs, rounds, order


def median(xs):
    xs = [x for x in xs if x is not None]
    return statistics.median(xs) if xs else None


def ratio(a, b):
    return a / b if a is not None and b else None


def best(rows, names, kind):
    return max((rows[n][kind] for n in names if rows[n][kind] is not None), default=None)


def fmt(x, width, digits):
    return f"{'-':>{width}}" if x is None else f"{x:>{width}.{digits}f}"


def main():
    out = sys.argv[1]
    runs, rounds, order = load(out)
    print(f"rounds: {len(rounds)}; Mrays/s at 1 thread, the median over the rounds; "
          "n/g: the median of the rounds' native/generic")
    summary = []
    for scene in order:
        per = {b: [runs[b][r][scene] for r in rounds if scene in runs[b][r]] for b in BUILDS}
        names = [n for n in per["generic"][0] if all(n in x for b in BUILDS for x in per[b])]
        embree = [n for n in names if n.startswith("embree")]
        ours = [n for n in names if not n.startswith(("embree", "obvhs"))]
        # Each row: a name and, per build and round, {kind: figure}.
        rows = [(n, {b: [x[n] for x in per[b]] for b in BUILDS}) for n in names]
        for label, group in [("best of ours", ours), ("best Embree", embree)]:
            rows.append((label, {b: [{k: best(x, group, k) for k in KINDS} for x in per[b]]
                                 for b in BUILDS}))
        bests = dict(rows[-2:])
        rows.append(("ours / Embree", {b: [{k: ratio(o[k], e[k]) for k in KINDS}
                                           for o, e in zip(bests["best of ours"][b],
                                                           bests["best Embree"][b])]
                                       for b in BUILDS}))
        print(f"\n{scene}")
        print(f"{'':24}" + "".join(f"{k:>23}" for k in KINDS))
        print(f"{'structure':24}" + f"{'generic':>9}{'native':>8}{'n/g':>6}" * len(KINDS))
        for name, fig in rows:
            cells = ""
            for k in KINDS:
                g = [x[k] for x in fig["generic"]]
                n = [x[k] for x in fig["native"]]
                digits = 2 if name == "ours / Embree" else 3
                cells += fmt(median(g), 9, digits) + fmt(median(n), 8, digits)
                cells += fmt(median([ratio(a, b) for a, b in zip(n, g)]), 6, 2)
            print(f"{name:24}{cells}")
        summary.append((scene, rows, ours, embree))

    print("\nnative/generic, the median over the structures of each one's n/g; "
          "ours over Embree (best over best) in each build")
    print(f"{'scene':24}{'kind':>11}{'ours n/g':>10}{'Embree n/g':>12}"
          f"{'ours/Embree generic':>21}{'native':>8}")
    for scene, rows, ours, embree in summary:
        fig = dict(rows)
        for k in KINDS:
            def nog(group):
                return median([median([ratio(n[k], g[k]) for n, g in
                                       zip(fig[s]["native"], fig[s]["generic"])]) for s in group])
            oe = fig["ours / Embree"]
            print(f"{scene:24}{k:>11}{fmt(nog(ours), 10, 2)}{fmt(nog(embree), 12, 2)}"
                  f"{fmt(median([x[k] for x in oe['generic']]), 21, 2)}"
                  f"{fmt(median([x[k] for x in oe['native']]), 8, 2)}")


main()
