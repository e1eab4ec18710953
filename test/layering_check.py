#!/usr/bin/env python3
"""The library's layers (docs/architecture.md), bottom first: a file of one layer includes only its own layer or a
layer below — in src/<layer>/ and include/pcl_neural_sdf/<layer>/, by `#include <pcl_neural_sdf/<layer>/...>` or
`#include "<layer>/..."`. Prints every upward include and exits 1 if there is one.

  python3 test/layering_check.py [REPOSITORY_ROOT]
"""
import os, re, sys

LAYERS = ["mesh", "io", "filters", "freehand", "sdf", "evaluation", "meshing", "surface", "simulation",
          "reconstruction", "calibration", "cli"]
root = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), ".."))
include = re.compile(r'^\s*#\s*include\s*[<"](?:pcl_neural_sdf/)?([a-z_]+)/')
bad, files = [], 0
for base in ("src", os.path.join("include", "pcl_neural_sdf")):
    for layer in LAYERS:
        folder = os.path.join(root, base, layer)
        for dirpath, _, names in os.walk(folder):
            for name in names:
                if not name.endswith((".h", ".hpp", ".cpp")):
                    continue
                path = os.path.join(dirpath, name)
                files += 1
                with open(path, encoding="utf-8") as f:
                    for number, line in enumerate(f, 1):
                        m = include.match(line)
                        if m and m.group(1) in LAYERS and LAYERS.index(m.group(1)) > LAYERS.index(layer):
                            bad.append("%s:%d: %s includes %s, a layer above it" % (os.path.relpath(path, root), number,
                                                                                   layer, m.group(1)))
print("\n".join(bad) if bad else "%d files, no upward include" % files)
sys.exit(1 if bad or files == 0 else 0)
