#!/usr/bin/env python3
"""The folders of src/ are layers; a file may include headers of its own layer and of the
layers below it, never above (docs/architecture.md), and no two files include each other
through a circle. Layers, lowest first:

    base < model < swarm < config < parallel < integrate < analysis < io < run < api < sweep < program < (src/main.c)

(api, the public C API, includes include/apfsim/apfsim.h, and so may its clients above it,
sweep and program: "apfsim/apfsim.h" is of api's layer;
include/apfsim/controller.h, the plugin ABI, depends on nothing and may be included anywhere.)

No source file found, or a folder that is not a known layer, is a failure."""
import pathlib
import re
import sys

LAYERS = ["base", "model", "swarm", "config", "parallel", "integrate", "analysis", "io", "run", "api", "sweep", "program"]
src = pathlib.Path(sys.argv[1])
include = re.compile(r'^#include "([a-z_]+)/([a-z_]+)\.h"', re.M)
failures = []
graph = {}
files = sorted(src.glob("*/*.[ch]")) + sorted(src.glob("*.c"))
implemented = {f"{p.parent.name}/{p.stem}" for p in files if p.suffix == ".c"}


def unit_of(layer, stem):
    """A .c and its .h are one unit; a header with no .c of its own (name_part.h)
    belongs to the unit it extends (exchange)."""
    if f"{layer}/{stem}" in implemented or "_" not in stem:
        return f"{layer}/{stem}"
    base = stem.rsplit("_", 1)[0]
    return unit_of(layer, base) if f"{layer}/{base}" in implemented or "_" in base else f"{layer}/{stem}"


if not files:
    failures.append(f"no source files under {src}")
for path in files:
    layer = path.parent.name if path.parent != src else "main"
    if layer not in LAYERS and layer != "main":
        failures.append(f"{path}: folder {layer} is not a layer of tests/layers.py")
        continue
    rank = LAYERS.index(layer) if layer != "main" else len(LAYERS)
    unit = unit_of(layer, path.stem)
    for used_layer, name in include.findall(path.read_text()):
        if used_layer == "apfsim" and (rank >= LAYERS.index("api") or name == "controller"):
            # api: the public header it implements; controller.h, the plugin ABI, includes
            # nothing and describes structs every layer may hand a plugin
            continue
        if used_layer not in LAYERS:
            failures.append(f"{path}: includes {used_layer}/{name}.h, not a layer")
            continue
        if LAYERS.index(used_layer) > rank:
            failures.append(f"{path}: {layer} includes {used_layer}/{name}.h, a higher layer")
        other = unit_of(used_layer, name)
        if other != unit:
            graph.setdefault(unit, set()).add(other)

# circles between units (a .c/.h pair is one unit)
state = {}


def visit(unit, trail):
    state[unit] = 1
    for other in sorted(graph.get(unit, ())):
        if state.get(other) == 1:
            failures.append("circle: " + " -> ".join(trail[trail.index(other):] + [other]))
        elif other not in state:
            visit(other, trail + [other])
    state[unit] = 2


for unit in sorted(graph):
    if unit not in state:
        visit(unit, [unit])
for failure in failures:
    print(f"FAIL: {failure}")
print(f"layers: {len(files)} files checked, {len(failures)} failed")
sys.exit(1 if failures else 0)
