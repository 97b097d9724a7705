#!/usr/bin/env python3
"""The cost of a traversal step, from callgrind profiles of `examples/step_cost`.

Each profile holds per-instruction costs (`--dump-instr=yes`) of `trace_all` and
what it calls. Every instruction is attributed through its chain of inlined frames
(llvm-addr2line -i): the innermost frame in a file of ours that is not a helper
decides, so that library code (core, glam) and small helpers (layout.rs, view.rs,
geom/aabb.rs, geom/ray.rs, the counters and mailboxes) count for the code that
inlined them:

  traversal     trace/stack.rs, trace/rope.rs, trace/grid.rs, lab/dda.rs
  intersection  geom/*.rs (the primitives' tests and their dispatch)
  leaf loop     prims_closest / prims_any / leaf_closest in trace/mod.rs
  dispatch      accel.rs, trace/tracer.rs, the example's loop

A function called out of line none of whose instructions is ours (`floorf`,
`GridHeader::cell_range`, libc) counts, with what it calls, for its call site.
The traversal's cost is divided by the counted steps; the intersection's and the
leaf loop's by the counted tests. A second table breaks the traversal's cost down
by the function of ours it lies in (a closure counts for its function).

usage: step_cost.py BINARY RUN... where RUN is LABEL=CALLGRIND_OUT:COUNTS_FILE
(the counts file is the example's standard output), the profiles made with
BINARY. Prints two Markdown tables.
"""

import re
import subprocess
import sys

EVENTS = ["Ir", "Dr", "Dw", "I1mr", "D1mr", "D1mw", "ILmr", "DLmr", "DLmw", "Bc", "Bcm", "Bi", "Bim"]
TRAVERSAL = ("src/trace/stack.rs", "src/trace/rope.rs", "src/trace/grid.rs", "src/lab/dda.rs")
LEAF_FNS = ("prims_closest", "prims_any", "leaf_closest")
HELPERS = ("src/geom/aabb.rs", "src/geom/ray.rs", "src/layout.rs", "src/view.rs",
           "src/trace/counters.rs", "src/trace/mailbox.rs")


def parse_profile(path):
    """The profile's self costs, `{(ob, fn, addr): events}`, and its calls,
    `[(ob, fn, addr, callee ob, callee fn, inclusive events)]`."""
    names = {}

    def name(kind, value):
        m = re.match(r"\((\d+)\)(?: (.*))?", value)
        if not m:
            return value
        if m.group(2) is not None:
            names[(kind, m.group(1))] = m.group(2)
        return names[(kind, m.group(1))]

    costs, calls, summary = {}, [], 0
    events, addr, ob, fn, cob, cfn, call = None, 0, None, None, None, None, False
    for line in open(path):
        line = line.rstrip("\n")
        if line.startswith("events:"):
            events = [EVENTS.index(e) for e in line.split()[1:]]
            continue
        if line.startswith("summary:"):
            summary = int(line.split()[1])
            continue
        key, eq, value = line.partition("=")
        if eq and key in ("ob", "cob", "fn", "cfn"):
            v = name("ob" if key.endswith("ob") else "fn", value)
            if key == "ob":
                ob = v
            elif key == "fn":
                fn = v
            elif key == "cob":
                cob = v
            else:
                cfn = v
            continue
        if key == "calls":
            call = True
            continue
        if events is None or not line or line[0] not in "0123456789+-*":
            continue
        parts = line.split()
        a = parts[0]
        if a.startswith("0x"):
            addr = int(a, 16)
        elif a[0] in "+-":
            addr += int(a, 16) if a[1:].startswith("0x") else int(a)
        row = [0] * len(EVENTS)
        for i, v in zip(events, parts[2:]):
            row[i] = int(v)
        if call:
            calls.append((ob, fn, addr, cob or ob, cfn, row))
            call, cob, cfn = False, None, None
        else:
            acc = costs.setdefault((ob, fn, addr), [0] * len(EVENTS))
            for i, v in enumerate(row):
                acc[i] += v
    return costs, calls, summary


def frames(binary, addrs):
    """The inline chain of each address, innermost first: [(function, file)]."""
    out = subprocess.run(["llvm-addr2line", "-a", "-i", "-f", "-C", "-e", binary],
                         input="\n".join(hex(a) for a in addrs), capture_output=True, text=True,
                         check=True).stdout.splitlines()
    chains, cur, i = {}, None, 0
    while i < len(out):
        if re.fullmatch(r"0x[0-9a-f]+", out[i]):
            cur = int(out[i], 16)
            chains[cur] = []
            i += 1
            continue
        fn, loc = out[i], out[i + 1] if i + 1 < len(out) else ""
        chains[cur].append((fn, loc.rsplit(":", 2)[0]))
        i += 2
    return chains


def short(fn):
    """`ropebsp::trace::grid::Dda::advance::h12…` or `advance<…>` as `advance`, a
    closure with its function."""
    fn = re.sub(r"::h[0-9a-f]{16}.*$", "", fn.replace("..", "::"))
    depth, out = 0, ""
    for ch in fn:
        depth += ch == "<"
        if depth == 0:
            out += ch
        depth -= ch == ">"
    parts = out.split("::")
    keep = 2 if parts[-1].startswith("{closure") and len(parts) > 1 else 1
    return "::".join(parts[-keep:]) or fn


def category(chain, symbol):
    """The category of an instruction by its inline chain, else by its symbol; and
    for traversal, the function of ours it lies in."""
    for i, (fn, file) in enumerate(chain):
        if file.endswith(TRAVERSAL):
            # A closure counts for the function of ours that holds it.
            names = [short(f) for f, where in chain[i:] if where.endswith(TRAVERSAL)]
            return "traversal", next((n for n in names if not n.startswith("{closure")), names[0])
        if "/src/geom/" in file and not file.endswith(HELPERS):
            return "intersection", None
        if file.endswith("src/trace/mod.rs") and fn.startswith(LEAF_FNS):
            return "leaf", None
        if file.endswith(("src/accel.rs", "src/trace/tracer.rs", "examples/step_cost.rs")):
            return "dispatch", None
    # An instruction of the function itself that no line of ours claims.
    symbol = (symbol or "").replace("..", "::")
    if re.search(r"ropebsp::(trace::(stack|rope|grid)|lab::dda)::", symbol):
        return "traversal", short(symbol)
    if re.search(r"ropebsp::geom::(triangle|polygon|sphere|cone|geometry)::", symbol):
        return "intersection", None
    return "other", None


def attribute(main, costs, calls, chains):
    """Costs by category, and the traversal's by function. A function none of whose
    instructions is ours (a helper called out of line, such as `floorf` or
    `GridHeader::cell_range`, or one of another object) counts, with what it
    calls, for the instruction calling it."""
    def cat(ob, fn, addr):
        return category(chains.get(addr, []), fn) if ob == main else ("other", None)

    fns = {}
    for (ob, fn, addr), row in costs.items():
        fns.setdefault((ob, fn), set()).add(cat(ob, fn, addr)[0])
    helper = {f for f, cats in fns.items() if cats == {"other"}}
    by, walk = {}, {}

    def add(k, row):
        for table, key in ((by, k[0]), (walk, k[1])):
            if key is None:
                continue
            acc = table.setdefault(key, [0] * len(EVENTS))
            for i, v in enumerate(row):
                acc[i] += v

    for (ob, fn, addr), row in costs.items():
        if (ob, fn) not in helper:
            add(cat(ob, fn, addr), row)
    for ob, fn, addr, cob, cfn, row in calls:
        if (ob, fn) in fns and (ob, fn) not in helper and (cob, cfn) in helper:
            add(cat(ob, fn, addr), row)
    return by, walk


def counts(path):
    text = open(path).read()
    m = re.search(r"rays (\d+) hits (\d+) steps (\d+) leaves (\d+) tests (\d+)", text)
    keys = ["rays", "hits", "steps", "leaves", "tests"]
    return dict(zip(keys, map(int, m.groups())))


def main():
    binary, runs = sys.argv[1], sys.argv[2:]
    profiles = []
    for run in runs:
        label, rest = run.split("=", 1)
        prof, cnt = rest.rsplit(":", 1)
        profiles.append((label, parse_profile(prof), counts(cnt)))
    main_ob = next(ob for _, (costs, _, _), _ in profiles for (ob, _, _) in costs if ob.endswith("/step_cost"))
    addrs = sorted({k[2] for _, (costs, _, _), _ in profiles for k in costs if k[0] == main_ob}
                   | {c[2] for _, (_, calls, _), _ in profiles for c in calls if c[0] == main_ob})
    chains = frames(binary, addrs)
    ev = {e: i for i, e in enumerate(EVENTS)}

    def pick(row, what):
        return {"Ir": row[ev["Ir"]], "Bc": row[ev["Bc"]], "Bcm": row[ev["Bcm"]],
                "D1": row[ev["D1mr"]] + row[ev["D1mw"]],
                "LL": row[ev["DLmr"]] + row[ev["DLmw"]] + row[ev["ILmr"]]}[what]

    cols = ["Ir", "Bc", "Bcm", "D1", "LL"]
    print("| scene, method | steps / ray | leaves / ray | tests / ray | traversal per step: "
          + ", ".join(cols) + " | per ray: " + ", ".join(cols)
          + " | traversal share of Ir | intersection per test: Ir, Bcm, D1 |")
    print("|---|---:|---:|---:|---|---|---:|---|")
    walks = []
    for label, (costs, calls, summary), c in profiles:
        by, walk = attribute(main_ob, costs, calls, chains)
        walks.append((label, walk, c["rays"]))
        zero = [0] * len(EVENTS)
        trav = by.get("traversal", zero)
        total = [sum(r[i] for r in by.values()) for i in range(len(EVENTS))]
        isect = [a + b for a, b in zip(by.get("intersection", zero), by.get("leaf", zero))]
        n, s, t = c["rays"], max(c["steps"], 1), max(c["tests"], 1)
        per_step = ", ".join(f"{pick(trav, k) / s:.2f}" for k in cols)
        per_ray = ", ".join(f"{pick(total, k) / n:.1f}" for k in cols)
        share = pick(trav, "Ir") / max(pick(total, "Ir"), 1)
        per_test = ", ".join(f"{pick(isect, k) / t:.2f}" for k in ("Ir", "Bcm", "D1"))
        other = pick(by.get("other", zero), "Ir") / max(pick(total, "Ir"), 1)
        print(f"| {label} | {c['steps'] / n:.2f} | {c['leaves'] / n:.2f} | {c['tests'] / n:.2f} "
              f"| {per_step} | {per_ray} | {share:.0%} | {per_test} |")
        if abs(pick(total, "Ir") - summary) > 0.005 * summary:
            print(f"<!-- {label}: categories sum to {pick(total, 'Ir')} Ir of {summary} -->")
        if other > 0.01:
            print(f"<!-- {label}: {other:.1%} of Ir unattributed -->")
    print()
    print("| scene, method | traversal by function: share of its Ir, of its Bcm; per ray Ir, Bcm, D1 |")
    print("|---|---|")
    for label, walk, n in walks:
        ir = sum(pick(r, "Ir") for r in walk.values())
        bcm = max(sum(pick(r, "Bcm") for r in walk.values()), 1)
        parts = [f"{name} {pick(r, 'Ir') / ir:.0%}, {pick(r, 'Bcm') / bcm:.0%}; "
                 f"{pick(r, 'Ir') / n:.0f}, {pick(r, 'Bcm') / n:.1f}, {pick(r, 'D1') / n:.2f}"
                 for name, r in sorted(walk.items(), key=lambda kv: -kv[1][0])
                 if pick(r, "Ir") >= 0.03 * ir]
        print(f"| {label} | " + " · ".join(parts) + " |")


if __name__ == "__main__":
    main()
