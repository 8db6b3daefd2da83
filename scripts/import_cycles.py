#!/usr/bin/env python3
"""Lists the file-import cycles of the workspace's Rust crates and exits 1 if there is one.

A file imports another when its code names a path into the other's module: `use crate::a::b`,
`use super::c`, or the same paths written inline (`crate::check::admissible(..)`,
`super::assemble::push_phases(..)`). A path is resolved to the deepest module file it reaches
(`crate::model::car::CarModel` is `model/car.rs`; `crate::check::admissible` is `check.rs`).
A module declaring its children (`mod car;`, `pub use car::CarModel;`) is no import: a parent
is made of its children. Unit-test modules (`#[cfg(test)] mod tests` and files named
`tests.rs`) are left out, since a test looks into what it tests. The cycles are the strongly
connected components of more than one file.

    python3 scripts/import_cycles.py [ROOT]      # ROOT: the workspace (default: this checkout)
"""
import os
import re
import sys

USE_OR_PATH = re.compile(r"\b(crate|super)((?:::[A-Za-z_][A-Za-z0-9_]*)+|::\{)")
BRACE_USE = re.compile(r"\buse\s+(crate|super)::((?:[A-Za-z_][A-Za-z0-9_]*::)*)\{([^}]*)\}", re.S)


def crates(root):
    """(crate name, src folder) of every crate: the root package's src/ and crates/*/src."""
    out = []
    if os.path.isdir(os.path.join(root, "src")):
        out.append(("funnelgen", os.path.join(root, "src")))
    cdir = os.path.join(root, "crates")
    if os.path.isdir(cdir):
        for name in sorted(os.listdir(cdir)):
            src = os.path.join(cdir, name, "src")
            if os.path.isdir(src):
                out.append((name, src))
    return out


def modules(src):
    """Module path (tuple) -> file, for every .rs file under src."""
    mods = {}
    for dirpath, _, files in os.walk(src):
        for f in files:
            if not f.endswith(".rs"):
                continue
            path = os.path.join(dirpath, f)
            rel = os.path.relpath(path, src)[:-3].split(os.sep)
            if rel[-1] in ("mod", "lib", "main"):
                rel = rel[:-1]
            mods[tuple(rel)] = path
    return mods


def strip(text):
    """The code without comments, strings, and `#[cfg(test)]` modules written inline."""
    text = re.sub(r"//[^\n]*", "", text)
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    text = re.sub(r'r#*"(?:.|\n)*?"#*', '""', text)
    text = re.sub(r'"(?:\\.|[^"\\])*"', '""', text)
    out, i = [], 0
    for m in re.finditer(r"#\[cfg\(test\)\]\s*(?:pub(?:\([^)]*\))?\s+)?mod\s+\w+\s*\{", text):
        if m.start() < i:
            continue
        out.append(text[i : m.start()])
        depth, j = 1, m.end()
        while j < len(text) and depth:
            depth += {"{": 1, "}": -1}.get(text[j], 0)
            j += 1
        i = j
    out.append(text[i:])
    return "".join(out)


def resolve(mods, here, kind, parts):
    """The deepest module `kind::parts` reaches from module `here`."""
    if kind == "crate":
        base = ()
    else:
        base = here[:-1] if here else ()
        while parts and parts[0] == "super":
            base, parts = base[:-1], parts[1:]
    best = base if base in mods else None
    for k in range(1, len(parts) + 1):
        cand = base + tuple(parts[:k])
        if cand in mods:
            best = cand
        else:
            break
    return best


def edges(mods):
    """(importer file, imported file) pairs of one crate."""
    out = set()
    for here, path in mods.items():
        if here and here[-1] == "tests":
            continue
        with open(path, encoding="utf-8") as f:
            code = strip(f.read())
        paths = []
        for m in BRACE_USE.finditer(code):
            prefix = [p for p in m.group(2).split("::") if p]
            for item in m.group(3).split(","):
                first = item.strip().split("::")[0].split(" ")[0]
                if first and first != "self":
                    paths.append((m.group(1), prefix + [first]))
                else:
                    paths.append((m.group(1), prefix))
        for m in USE_OR_PATH.finditer(code):
            if m.group(2) == "::{":
                continue
            paths.append((m.group(1), [p for p in m.group(2).split("::") if p]))
        for kind, parts in paths:
            target = resolve(mods, here, kind, parts)
            if target is None or target == here:
                continue
            # A module naming its own descendant is made of it, not importing it.
            if target[: len(here)] == here:
                continue
            out.add((path, mods[target]))
    return out


def cycles(nodes, edge_set):
    """Strongly connected components of more than one node (Tarjan)."""
    graph = {n: [] for n in nodes}
    for a, b in edge_set:
        graph[a].append(b)
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    sys.setrecursionlimit(10000)
    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def main():
    root = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), ".."))
    found = []
    files = 0
    for name, src in crates(root):
        mods = modules(src)
        files += len(mods)
        e = edges(mods)
        for comp in cycles(list(mods.values()), e):
            found.append((name, comp, e))
    for name, comp, e in found:
        rel = [os.path.relpath(p, root) for p in comp]
        print(f"cycle in {name}: {', '.join(rel)}")
        for a, b in sorted(e):
            if a in comp and b in comp:
                print(f"  {os.path.relpath(a, root)} -> {os.path.relpath(b, root)}")
    print(f"{len(found)} import cycles in {files} files")
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
