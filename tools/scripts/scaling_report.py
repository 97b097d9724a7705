#!/usr/bin/env python3
"""Tables (Markdown) and the plot of docs/scaling.md from the output of
tools/scripts/scaling.sh OUTDIR stats and OUTDIR measure.
Usage: tools/scripts/scaling_report.py OUTDIR [PNG]   (needs matplotlib for PNG)"""
import json, os, re, sys

out = sys.argv[1]
png = sys.argv[2] if len(sys.argv) > 2 else None
order = ["tetra", "balls", "gears", "mount", "rings", "tree"]
rows = {g: [] for g in order}
for f in sorted(os.listdir(out)):
    m = re.match(r"(\w+)-(\d+)-stats\.txt$", f)
    if not m:
        continue
    g, n = m.group(1), int(m.group(2))
    s = open(os.path.join(out, f)).read()
    j = re.search(r"^\{.*\}$", s, re.M)
    if not j:
        continue
    j = json.loads(j.group(0))
    t = j["trees"][0]
    wall = re.search(r"Elapsed \(wall clock\).*: (\S+)", s).group(1)
    rss = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", s).group(1))
    r = dict(n=n, prims=j["primitives"], x=t["neighbours_per_face"], nodes=t["nodes"],
             leaves=t["leaves"], depth=t["depth"], bare=t["bytes_without_ropes"],
             ropes=t["bytes_without_ropes"] + t["arrays"]["ropes"] + t["arrays"]["leaf boxes"],
             trees=t["bytes"], build=t["build_ms"], wall=wall, rss=rss)
    mf = os.path.join(out, f"{g}-{n}-measure.txt")
    ms = open(mf).read() if os.path.exists(mf) else ""
    for k in ["C/B", "B/A"]:
        q = re.search(r"TTR %s: ([\d.]+) \[([\d.]+), ([\d.]+)\]" % re.escape(k), ms)
        r[k] = tuple(map(float, q.groups())) if q else None
    q = re.search(r"(\d+) × \d+ eye rays", ms)
    r["eye"] = q.group(1) if q else "-"
    rows[g].append(r)

def fmt(v):
    return "-" if v is None else f"{v[0]:.3f} [{v[1]:.3f}, {v[2]:.3f}]"

for g in order:
    rs = sorted(rows[g], key=lambda r: r["prims"])
    print(f"\n### {g}\n")
    print("| scene | primitives | C(x) | nodes | leaves | depth | bytes bare | with ropes | with rope trees | bytes/prim bare / ropes / trees | build | TTR C/B | TTR B/A |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|---|---|")
    for r in rs:
        p = r["prims"]
        print(f"| spd:{g}:{r['n']} | {p} | {r['x']:.3f} | {r['nodes']} | {r['leaves']} | {r['depth']} | {r['bare']} | {r['ropes']} | {r['trees']} "
              f"| {r['bare']/p:.1f} / {r['ropes']/p:.1f} / {r['trees']/p:.1f} | {r['build']:.0f} ms | {fmt(r['C/B'])} | {fmt(r['B/A'])} |")

if png:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axs = plt.subplots(1, 2, figsize=(8, 3.2), dpi=80, sharex=True)
    for ax, k in zip(axs, ["C/B", "B/A"]):
        for g in order:
            rs = [r for r in sorted(rows[g], key=lambda r: r["prims"]) if r[k]]
            if rs:
                x = [r["prims"] for r in rs]
                y = [r[k][0] for r in rs]
                lo = [r[k][0] - r[k][1] for r in rs]
                hi = [r[k][2] - r[k][0] for r in rs]
                ax.errorbar(x, y, yerr=[lo, hi], marker="o", ms=3, capsize=2, label=g)
        ax.axhline(1.0, color="grey", lw=0.8)
        ax.set_xscale("log")
        if k == "B/A":
            ax.set_yscale("log")
        ax.set_xlabel("primitives")
        ax.set_title(f"TTR {k} (paper's termination)", fontsize=10)
    axs[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(png)
