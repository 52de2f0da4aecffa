#!/usr/bin/env python3
"""Instructions per stage of a solve, from callgrind profiles of
examples/profile_stages.rs (docs/profile.md).

    python3 examples/profile_stages.py BINARY OUT.cg [OUT.cg ...]

Each OUT.cg is written by
`valgrind --tool=callgrind --dump-instr=yes --toggle-collect='profile_stages::measured' BINARY ...`.
Most stages (probe, verify, the goal path, ...) are inlined into
`Solver::attempt`, so callgrind_annotate cannot tell them apart; this script
maps every instruction and call site to its chain of inlined functions
(`addr2line -i`) and charges its cost, with the inclusive cost of calls, to
the outermost stage in that chain. Inside `riemannian::solve` it splits by
the source line of `solve` itself (inner CG loop, preconditioner, ...).
Prints markdown tables: instructions per goal and the share of each stage,
the parts of riemannian::solve, and the top functions by self cost. (Call
counts are not printed: under --toggle-collect callgrind counts the calls
of the uncollected first pass too; the costs are the collected ones only.)
Needs only Python 3 and binutils' addr2line.
"""

import re
import subprocess
import sys
from collections import defaultdict

# Functions whose bodies are charged instruction by instruction (the solve's
# spine); calls out of any other function are charged whole.
SPINE = [
    r"^profile_stages::measured$",
    r"^edmik::solver::Solver::solve_from$",
    r"^edmik::solver::Solver::run$",
    r"^edmik::solver::Solver::search$",
    r"<impl edmik::solver::Solver>::attempt$",
]

# Stage of a frame or callee name; the outermost match in an inline chain wins.
STAGES = [
    ("start", r"<impl edmik::solver::Solver>::start_for$"),
    ("restart starts", r"<impl edmik::solver::Solver>::(pool_start|random_start)$"),
    ("graph update", r"::(points_at|place_anchors|anchor_edges|anchor_at|graph_for)$"),
    ("goal path", r"<impl edmik::solver::Solver>::(goal_path|follow)$"),
    ("trust region", r"^edmik::riemannian::solve$"),
    ("recovery", r"^edmik::recover::(recover|align_anchors)$"),
    ("probes", r"<impl edmik::solver::Solver>::probe$"),
    ("polish", r"<impl edmik::solver::Solver>::polish$"),
    ("verification", r"<impl edmik::solver::Solver>::(verify|flipped|try_flips)$"),
]
ORDER = [s for s, _ in STAGES] + ["other"]

SOLVE = r"^edmik::riemannian::solve$"


def solve_parts(path):
    """Parts of riemannian::solve by its source lines: [(name, first, last)],
    the first match wins."""
    src = open(path).read().split("\n")

    def at(text, start=0):
        return next(i + 1 for i in range(start, len(src)) if text in src[i])

    begin = at("pub fn solve(")
    cg, ratio = at("ws.eta.fill(0.0);", begin), at("// Retraction and ratio test.", begin)
    end = at("    Report {", ratio)
    one = lambda text: (at(text, begin),) * 2
    return [
        ("gradient + linearization", *one("let mut f = cost.eval_linearized(")),
        ("gradient + linearization", *one("f = cost.eval_linearized(x, &mut ws.g")),
        ("preconditioner", *one("cost.preconditioner(")),
        ("inner CG: Hessian-vector products", *one("cost.hess_vec_at(")),
        ("inner CG: vector operations", cg, ratio - 1),
        ("trial cost", *one("let f_trial = cost.eval(")),
        ("trial step + ratio test", ratio, end - 1),
    ]


def parse(path):
    """Self cost per (fn, addr); calls per (fn, addr) -> [(callee, count, cost)]."""
    names = {"fn": {}, "fl": {}}
    self_cost = defaultdict(int)
    calls = defaultdict(list)
    fn = cfn = None
    last = 0
    pending = None
    cmd = ""

    def name(kind, text):
        m = re.match(r"\((\d+)\)(?: (.*))?$", text)
        if not m:
            return text
        if m.group(2) is not None:
            names[kind][m.group(1)] = m.group(2)
        return names[kind][m.group(1)]

    for line in open(path):
        line = line.rstrip("\n")
        if not line:
            continue
        c = line[0]
        if c.isdigit() or c in "+-*":
            parts = line.split()
            a = parts[0]
            if a == "*":
                addr = last
            elif a[0] in "+-":
                addr = last + int(a)
            else:
                addr = int(a, 0)
            last = addr
            cost = int(parts[-1]) if len(parts) > 2 else 0
            if pending is not None:
                calls[(fn, addr)].append((cfn, pending, cost))
                pending = None
            else:
                self_cost[(fn, addr)] += cost
            continue
        key, _, val = line.partition("=")
        if key == "fn":
            fn = name("fn", val)
        elif key == "cfn":
            cfn = name("fn", val)
        elif key in ("fl", "fi", "fe", "cfi", "cfl"):
            name("fl", val)
        elif key == "calls":
            pending = int(val.split()[0])
        elif line.startswith("cmd:"):
            cmd = line[4:].strip()
    return self_cost, calls, cmd


def inline_chains(binary, addrs):
    """addr -> [(function, line)] from innermost to outermost (addr2line -i)."""
    addrs = sorted(addrs)
    text = "\n".join(hex(a) for a in addrs) + "\n"
    out = subprocess.run(
        ["addr2line", "-i", "-f", "-C", "-a", "-e", binary],
        input=text, capture_output=True, text=True, check=True,
    ).stdout.split("\n")
    chains, cur = {}, None
    i = 0
    while i < len(out):
        l = out[i]
        if l.startswith("0x"):
            cur = int(l, 16)
            chains[cur] = []
            i += 1
            continue
        if cur is not None and i + 1 < len(out):
            where = out[i + 1]
            m = re.search(r":(\d+)", where)
            chains[cur].append((l.strip(), int(m.group(1)) if m else 0))
            i += 2
            continue
        i += 1
    return chains


def stage_of(names):
    """The outermost stage among `names` (outermost first), or None."""
    for n in names:
        for stage, pat in STAGES:
            if re.search(pat, n):
                return stage
    return None


def analyse(binary, path, parts):
    self_cost, calls, cmd = parse(path)
    fns = {f for f, _ in self_cost} | {f for f, _ in calls}
    spine = {f for f in fns if any(re.search(p, f) for p in SPINE)}
    solve = {f for f in fns if re.search(SOLVE, f)}
    wanted = {a for (f, a) in list(self_cost) + list(calls) if f in spine or f in solve}
    chains = inline_chains(binary, wanted)
    # The profile must come from this very binary: every address's outermost
    # function is the one callgrind names.
    wrong = sum(1 for (f, a) in list(self_cost) + list(calls)
                if a in wanted and chains.get(a) and chains[a][-1][0] != f)
    if wrong:
        sys.exit(f"{path}: {wrong} addresses fall in other functions in {binary}: "
                 "profile and binary differ (rebuilt since?)")
    total = sum(self_cost.values())
    stages = defaultdict(int)
    for (f, a), c in self_cost.items():
        if f in spine:
            frames = [n for n, _ in reversed(chains.get(a, []))][1:]
            stages[stage_of(frames) or "other"] += c
    n_goals = 0
    for (f, a), cs in calls.items():
        n_goals += sum(n for g, n, _ in cs if g == "profile_stages::measured" and f != g)
        if f not in spine:
            continue
        frames = [n for n, _ in reversed(chains.get(a, []))][1:]
        for callee, _, c in cs:
            if callee not in spine:
                stages[stage_of(frames) or stage_of([callee]) or "other"] += c
    own = defaultdict(int)
    for (f, _), c in self_cost.items():
        own[f] += c
    # Inside riemannian::solve: by the line of solve itself.
    inner = defaultdict(int)
    for (f, a), c in self_cost.items():
        if f in solve:
            inner[solve_part(chains.get(a, []), parts)] += c
    for (f, a), cs in calls.items():
        if f in solve:
            for callee, _, c in cs:
                inner[solve_part(chains.get(a, []), parts)] += c
    return cmd, total, n_goals, stages, inner, own


def solve_part(chain, parts):
    """The part of riemannian::solve an address of it belongs to."""
    line = chain[-1][1] if chain else 0
    for name, lo, hi in parts:
        if lo <= line <= hi:
            return name
    return "set-up and tests"


def label(cmd):
    """A run's name from its command: arm or scene, class, first attempt only."""
    a = cmd.split()[1:]
    what = a[1] if a and a[0] == "free-space" else " ".join(
        [a[1].split("/")[-1].removesuffix(".json"), a[2]] if len(a) > 2 else a)
    cls = a[a.index("--class") + 1] if "--class" in a else "all"
    return f"{what} {cls}" + (" (1st attempt)" if "--first" in a else "")


def table(head, rows):
    print("| " + " | ".join(head) + " |")
    print("|---|" + "---:|" * (len(head) - 1))
    for r in rows:
        print("| " + " | ".join(r) + " |")
    print()


def main():
    if len(sys.argv) < 3:
        print(__doc__)
        sys.exit(2)
    binary, files = sys.argv[1], sys.argv[2:]
    parts = solve_parts("src/riemannian.rs")
    names = list(dict.fromkeys([p[0] for p in parts] + ["set-up and tests"]))
    runs = [analyse(binary, p, parts) for p in files]
    pct = lambda x, t: f"{100 * x / t:.1f}"
    print("Share of instructions (inclusive, %) per stage\n")
    table(["run", "goals", "kIr/goal"] + ORDER, [
        [label(cmd), str(n), f"{t / max(n, 1) / 1e3:,.0f}"] + [pct(s.get(st, 0), t) for st in ORDER]
        for cmd, t, n, s, _, _ in runs])
    print("Inside riemannian::solve (all calls, goal path included), % of all instructions\n")
    table(["run"] + names, [
        [label(cmd)] + [pct(inn.get(k, 0), t) for k in names] for cmd, t, _, _, inn, _ in runs])
    own = defaultdict(int)
    for r in runs:
        for f, c in r[5].items():
            own[f] += c
    total = sum(r[1] for r in runs)
    print("Top functions by self cost (what is inlined into them included), all runs together\n")
    table(["function", "% of Ir"], [
        [f"`{f}`", pct(c, total)] for f, c in sorted(own.items(), key=lambda x: -x[1])[:12]])
    for cmd, t, n, _, _, _ in runs:
        print(f"- {label(cmd)}: {n} goals, {t:,} Ir: `{cmd}`")


if __name__ == "__main__":
    main()
