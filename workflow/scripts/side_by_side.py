#!/usr/bin/env python3
"""The meshes of one dataset side by side, each coloured by its distance to the truth (pcl_mesh_render PNGs).
  side_by_side.py out.png title label=picture.png ..."""
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import matplotlib.image as mpimg

out, title, items = sys.argv[1], sys.argv[2], [a.partition("=") for a in sys.argv[3:]]
fig, axes = plt.subplots(1, len(items), figsize=(4 * len(items), 3.6), squeeze=False)
for ax, (label, _, path) in zip(axes[0], items):
    ax.imshow(mpimg.imread(path))
    ax.set_title(label)
    ax.axis("off")
fig.suptitle(title)
fig.tight_layout()
fig.savefig(out, dpi=110)
