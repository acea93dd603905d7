#!/usr/bin/env python3
"""The module import graph of one crate, from its `use` lines and inline `crate::` paths.

    tools/import_graph.py [crates/core/src] [--depth N] [--edges]

Every `.rs` file is a module (`a/b.rs` and `a/b/mod.rs` are `a::b`). A path `crate::x::y::Z`
or `super::y` inside a file is resolved to the longest module prefix that exists, and the
file's module gets an edge to it (tests included: a test's import is an import too). With
`--depth N` modules are merged to their first N path components (`integrator::decomp` at
depth 2). Imports between a module and its own submodules are left out: a parent naming its
children and a child using its parent's types are one unit, not a cycle. The script prints the strongly connected components of more than one module (the
import cycles), with `--edges` every edge, and with `--separate a,b,c` every import between
two of those modules' trees. It exits 1 if it found a cycle or such an import.
"""

import argparse
import os
import re
import sys
from collections import defaultdict

PATH_RE = re.compile(r"\b(crate|super|self)((?:::[A-Za-z_][A-Za-z0-9_]*)+)")


def module_of(root, path):
    rel = os.path.relpath(path, root)[:-3].split(os.sep)
    if rel[-1] in ("mod", "lib"):
        rel = rel[:-1]
    return tuple(rel)


def strip_comments(text):
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    return "\n".join(line.split("//")[0] for line in text.splitlines())


def expand_groups(text, bare=None):
    """Turns `use crate::a::{b, c::{d, e}}` into the paths `crate::a::b`, `crate::a::c::d`, …"""
    out = []

    def split_top(s):
        depth, cur, parts = 0, "", []
        for ch in s:
            if ch == "{":
                depth += 1
            elif ch == "}":
                depth -= 1
            if ch == "," and depth == 0:
                parts.append(cur)
                cur = ""
            else:
                cur += ch
        parts.append(cur)
        return [p.strip() for p in parts if p.strip()]

    def walk(prefix, body):
        for item in split_top(body):
            m = re.match(r"([A-Za-z_][A-Za-z0-9_:]*?)::\{(.*)\}$", item, re.S)
            if m:
                walk(prefix + "::" + m.group(1), m.group(2))
            else:
                name = item.split(" as ")[0].strip()
                out.append(prefix if name == "self" else prefix + "::" + name)

    heads = r"[a-z_][a-z0-9_]*" if bare else r"crate|super|self"
    for m in re.finditer(r"\buse\s+((?:" + heads + r")(?:::[A-Za-z_][A-Za-z0-9_]*)*)::\{", text):
        if bare and (m.group(1).split("::")[0] in ("crate", "super", "self") or not bare(m.group(1).split("::")[0])):
            continue
        start = m.end()
        depth, i = 1, start
        while i < len(text) and depth:
            depth += {"{": 1, "}": -1}.get(text[i], 0)
            i += 1
        walk(m.group(1), text[start : i - 1])
    return out


def resolve(modules, here, is_mod_file, head, rest):
    parts = [p for p in rest.split("::") if p]
    if head == "crate":
        base = []
    elif head == "super":
        base = list(here[:-1])
    else:
        base = list(here)
    # `super::super::x`
    while parts and parts[0] == "super":
        base = base[:-1]
        parts = parts[1:]
    full = base + parts
    for n in range(len(full), 0, -1):
        if tuple(full[:n]) in modules:
            return tuple(full[:n])
    return None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("root", nargs="?", default="crates/core/src")
    ap.add_argument("--depth", type=int, default=0)
    ap.add_argument("--edges", action="store_true")
    ap.add_argument(
        "--separate",
        default="",
        help="comma-separated modules that must not import one another (e.g. the methods)",
    )
    args = ap.parse_args()

    files = {}
    for dirpath, _, names in os.walk(args.root):
        for name in names:
            if name.endswith(".rs"):
                path = os.path.join(dirpath, name)
                files[module_of(args.root, path)] = path
    modules = set(files)

    def merge(m):
        return m[: args.depth] if args.depth else m

    edges = defaultdict(set)
    for mod, path in files.items():
        is_mod_file = os.path.basename(path) in ("mod.rs", "lib.rs")
        text = strip_comments(open(path, encoding="utf-8").read())
        paths = [(m.group(1), m.group(2)) for m in PATH_RE.finditer(text)]
        for p in expand_groups(text):
            head, _, rest = p.partition("::")
            paths.append((head, "::" + rest))
        # A path that starts with a child module's name (`decomp::Thing` in `integrator/mod.rs`).
        for m in re.finditer(r"(?<![:\w])([a-z_][a-z0-9_]*)((?:::[A-Za-z_][A-Za-z0-9_]*)+)", text):
            if mod + (m.group(1),) in modules:
                paths.append(("self", "::" + m.group(1) + m.group(2)))
        for p in expand_groups(text, bare=lambda head: mod + (head,) in modules):
            head, _, rest = p.partition("::")
            paths.append(("self", "::" + p))
        for head, rest in paths:
            target = resolve(modules, mod, is_mod_file, head, rest)
            if target is None or target == ():
                continue
            a, b = merge(mod), merge(target)
            # A module and its own submodules are one unit (a parent names its children, a
            # child uses its parent's types): only imports across units make cycles.
            if a != b and a[: len(b)] != b and b[: len(a)] != a:
                edges[a].add(b)

    nodes = sorted(set(merge(m) for m in modules if m))
    index, low, on_stack, stack, sccs = {}, {}, set(), [], []
    counter = [0]
    sys.setrecursionlimit(10000)

    def strongconnect(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in edges.get(v, ()):
            if w not in index:
                strongconnect(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            sccs.append(comp)

    for v in nodes:
        if v not in index:
            strongconnect(v)

    name = lambda m: "::".join(m)
    print(f"{len(nodes)} modules, {sum(len(v) for v in edges.values())} edges")
    if args.edges:
        for a in sorted(edges):
            print(f"{name(a)} -> {', '.join(sorted(name(b) for b in edges[a]))}")
    status = 0
    separate = [tuple(m.split("::")) for m in args.separate.split(",") if m]
    unit = lambda m: next((u for u in separate if m[: len(u)] == u), None)
    crossing = sorted(
        (a, b) for a in edges for b in edges[a] if unit(a) and unit(b) and unit(a) != unit(b)
    )
    for a, b in crossing:
        print(f"forbidden import: {name(a)} -> {name(b)}")
        status = 1
    if separate and not crossing:
        print(f"no import between {', '.join(name(u) for u in separate)}")
    cycles = [sorted(c) for c in sccs if len(c) > 1]
    if not cycles:
        print("no import cycle")
    for c in sorted(cycles, key=len, reverse=True):
        print(f"cycle of {len(c)}: {', '.join(name(m) for m in c)}")
        status = 1
    return status


if __name__ == "__main__":
    sys.exit(main())
