#!/usr/bin/env python3
# Module import graph of a crate's src/ (issue 12: no module circle, no crate::cli outside src/cli/): a file is a module; an edge a -> b for each
# `crate::`/`super::` path in a that names module b (longest existing module prefix).
# Edges between a module and its own ancestors (mod.rs declaring / re-exporting children,
# children naming their parent) are kept apart: they are the tree, not a circle.
import os, re, sys
# usage: module_graph.py SRC_DIR [--no-tests]; exit status 1 if there is a circle or a
# `crate::cli` path outside src/cli/ and main.rs. Run by tests/module_graph.rs.
root = sys.argv[1]
mods = {}
for d, _, fs in os.walk(root):
    for f in fs:
        if not f.endswith('.rs'): continue
        p = os.path.join(d, f)
        rel = os.path.relpath(p, root)[:-3].split(os.sep)
        if rel[-1] == 'mod': rel = rel[:-1]
        if rel in (['lib'],): rel = []
        if rel == ['main']: rel = ['<main>']
        mods[tuple(rel)] = p
def resolve(path):
    for k in range(len(path), -1, -1):
        if tuple(path[:k]) in mods: return tuple(path[:k])
edges = set()
pat = re.compile(r'\b(crate|super)((?:::[A-Za-z_][A-Za-z0-9_]*)+)')
grp = re.compile(r'\b(crate|super)((?:::[A-Za-z_][A-Za-z0-9_]*)*)::\{([^;]*?)\};', re.S)
for m, p in mods.items():
    src = open(p).read()
    src = re.sub(r'//[^\n]*', '', src)
    if '--no-tests' in sys.argv: src = src.split('#[cfg(test)]')[0]
    here = list(m) if not p.endswith('mod.rs') and m != () else list(m)
    def base(kind):
        if kind == 'crate': return []
        # super of a file module a/b.rs is a; of a/b/mod.rs is a
        return list(m[:-1])
    paths = []
    for kind, rest in pat.findall(src):
        paths.append(base(kind) + rest.strip(':').split('::'))
    for kind, rest, inner in grp.findall(src):
        pre = base(kind) + [x for x in rest.strip(':').split('::') if x]
        for item in re.split(r'[,{}\s]+', inner):
            item = item.strip()
            if item and item not in ('self',):
                paths.append(pre + item.split('::'))
    for path in paths:
        t = resolve(path)
        if t is None or t == m: continue
        if m[:len(t)] == t or t[:len(m)] == m: continue  # ancestor / descendant
        edges.add((m, t))
# Tarjan SCC
import itertools
adj = {m: [] for m in mods}
for a, b in edges: adj[a].append(b)
idx = {}; low = {}; st = []; on = set(); out = []; c = itertools.count()
sys.setrecursionlimit(10000)
def sc(v):
    idx[v] = low[v] = next(c); st.append(v); on.add(v)
    for w in adj[v]:
        if w not in idx: sc(w); low[v] = min(low[v], low[w])
        elif w in on: low[v] = min(low[v], idx[w])
    if low[v] == idx[v]:
        comp = []
        while True:
            w = st.pop(); on.discard(w); comp.append(w)
            if w == v: break
        out.append(comp)
for v in mods:
    if v not in idx: sc(v)
cyc = [c for c in out if len(c) > 1]
print(f"{len(mods)} modules, {len(edges)} import edges between non-nested modules")
# top-level modules too
top = set((a[0] if a else '<lib>', b[0] if b else '<lib>') for a, b in edges)
top = {(a, b) for a, b in top if a != b}
print("module circles (file level):", "none" if not cyc else ["<->".join("::".join(x) for x in c) for c in cyc])
tadj = {}
for a, b in top: tadj.setdefault(a, set()).add(b)
# top-level SCCs
nodes = set(x for e in top for x in e)
def closure(a):
    s, todo = set(), [a]
    while todo:
        x = todo.pop()
        for n in tadj.get(x, ()):
            if n not in s: s.add(n); todo.append(n)
    return s
cl = {n: closure(n) for n in nodes}
tc = sorted({tuple(sorted({a} | {b for b in nodes if b in cl[a] and a in cl[b]})) for a in nodes if any(a in cl[b] and b in cl[a] for b in nodes)})
print("top-level module circles:", tc if tc else "none")

cli_users = sorted("::".join(a) for a, b in edges if b[:1] == ('cli',) and a[:1] not in (('cli',), ('<main>',)))
print("crate::cli used outside src/cli/ and main.rs:", cli_users if cli_users else "none")
sys.exit(1 if (cyc or tc or cli_users) else 0)
