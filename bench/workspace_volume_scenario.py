#!/usr/bin/env python3
"""Writes plate-u-hole scaled to FACTOR times its cell's volume, for bench/workspace_volume.sh.

The cell is scaled by s = FACTOR^(1/3) about the centre of its floor (x, y about 0, z from the
floor up): the workspace box and the placements' origin box become s times as long on every side
(FACTOR times the volume each). The obstacles are the same: the wall with its U-shaped hole stays
where it is, as it is, and grows solid boxes to span the bigger cell (so the hole is still the only
way between the two rooms); the walls all round, the floor and the ceiling move out to enclose the
bigger workspace, 1 mm clear of it as in the original. The new space is known free: the scenario's
map is rasterised from these boxes with the workspace (grown by the clearance's reach) marked free,
as for every box scenario. Start, goal, object, library and planner settings stay as they are.
BUDGET "shipped" keeps the scenario's budget; "scaled" multiplies its per-query work (collision
checks, new nodes and edges) and the roadmap's node cap by FACTOR: the same work per volume.

  workspace_volume_scenario.py SCENARIO FACTOR SEED BUDGET OUT
"""
import math
import os
import sys

import yaml

WALL = 0.009   # thickness of the walls all round (m), as in the original scene
GAP = 0.001    # their clearance from the workspace (m)
ENCLOSURE = {"floor", "ceiling", "wall-x-min", "wall-x-max", "wall-y-min", "wall-y-max"}


def r(v):
    """Rounded to a nanometre, so that factor 1 gives the original's numbers exactly."""
    return [round(x, 9) + 0.0 for x in v]


def enclosure(lo, hi):
    """The six slabs 1 mm outside the workspace box [lo, hi], as the original scene draws them."""
    e = WALL + GAP
    return [(n, r(a), r(b)) for n, a, b in [
        ("floor", [lo[0] - e, lo[1] - e, lo[2] - e], [hi[0] + e, hi[1] + e, lo[2] - GAP]),
        ("ceiling", [lo[0] - e, lo[1] - e, hi[2] + GAP], [hi[0] + e, hi[1] + e, hi[2] + e]),
        ("wall-x-min", [lo[0] - e, lo[1] - e, lo[2]], [lo[0] - GAP, hi[1] + e, hi[2]]),
        ("wall-x-max", [hi[0] + GAP, lo[1] - e, lo[2]], [hi[0] + e, hi[1] + e, hi[2]]),
        ("wall-y-min", [lo[0], lo[1] - e, lo[2]], [hi[0], lo[1] - GAP, hi[2]]),
        ("wall-y-max", [lo[0], hi[1] + GAP, lo[2]], [hi[0], hi[1] + e, hi[2]]),
    ]]


def scale_box(box, s):
    """A box scaled by s about the floor's centre (0, 0, z_min of the box's own floor at 0)."""
    return {"min": r([v * s for v in box["min"]]), "max": r([v * s for v in box["max"]])}


def main(argv):
    if len(argv) != 6 or argv[4] not in ("shipped", "scaled"):
        sys.exit(__doc__)
    src, factor, seed, budget_kind, out = argv[1], float(argv[2]), int(argv[3]), argv[4], argv[5]
    if not factor >= 1.0:
        sys.exit(f"FACTOR must be at least 1, got {argv[2]}")
    with open(src) as f:
        sc = yaml.safe_load(f)
    s = factor ** (1.0 / 3.0)
    old_ws = sc["workspace"]
    if old_ws["min"][2] != 0.0 or abs(old_ws["min"][0] + old_ws["max"][0]) > 1e-12 or \
            abs(old_ws["min"][1] + old_ws["max"][1]) > 1e-12:
        sys.exit("expected a workspace centred on x = y = 0 with its floor at z = 0")
    ws = scale_box(old_ws, s)
    sc["workspace"] = ws
    origin = sc["placements"]["origin"]
    sc["placements"]["origin"] = scale_box(origin, s)

    boxes = sc["obstacles"]["boxes"]
    walls_all_round = {b["name"]: b for b in boxes if b["name"] in ENCLOSURE}
    # The original's walls all round must be what enclosure() draws for it, else this is not the
    # scene this script knows.
    for name, lo, hi in enclosure(old_ws["min"], old_ws["max"]):
        b = walls_all_round.get(name)
        if b is None or any(abs(a - c) > 1e-9 for a, c in zip(b["min"] + b["max"], lo + hi)):
            sys.exit(f"{src}: its {name} is not 1 mm outside its workspace; cannot scale it")
    kept = [b for b in boxes if b["name"] not in ENCLOSURE]
    divider = [b for b in kept if b["name"] == "wall"]
    y0 = min(b["min"][1] for b in divider)
    y1 = max(b["max"][1] for b in divider)
    x0, x1 = old_ws["min"][0], old_ws["max"][0]
    z1 = old_ws["max"][2]
    fill = []
    if s > 1.0:
        fill = [
            {"name": "wall-extension", "min": r([ws["min"][0], y0, 0.0]),
             "max": r([x0, y1, ws["max"][2]])},
            {"name": "wall-extension", "min": r([x1, y0, 0.0]),
             "max": r([ws["max"][0], y1, ws["max"][2]])},
            # 1 mm above the old cell's top, as its ceiling was: no voxel of the hole is marked.
            {"name": "wall-extension", "min": r([x0, y0, z1 + GAP]),
             "max": r([x1, y1, ws["max"][2]])},
        ]
    sc["obstacles"]["boxes"] = (
        [{"name": n, "min": lo, "max": hi} for n, lo, hi in enclosure(ws["min"], ws["max"])]
        + kept + fill)

    folder = os.path.dirname(os.path.abspath(src))
    sc["object"] = os.path.normpath(os.path.join(folder, sc["object"]))
    sc["name"] = f"{sc['name']}-x{argv[2]}"
    sc["description"] = f"{sc['description']}; cell scaled to {argv[2]}x its volume"
    sc["planner"]["seed"] = seed
    if budget_kind == "scaled":
        # The defaults are WorkBudget's (planner/include/deformd/planner/roadmap/roadmap_planner.h).
        budget = sc.setdefault("budget", {})
        for key, default in (("max_collision_checks", 200000), ("max_nodes", 100000),
                             ("max_new_nodes", 20000), ("max_new_edges", 500000)):
            budget[key] = int(round(budget.get(key, default) * factor))
    with open(out, "w") as f:
        f.write(f"# generated by bench/workspace_volume_scenario.py from {src}, factor {argv[2]}, "
                f"s = {s:.6f}, budget {budget_kind}\n")
        yaml.safe_dump(sc, f, sort_keys=False, default_flow_style=None)


if __name__ == "__main__":
    main(sys.argv)
