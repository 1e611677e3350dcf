#!/usr/bin/python3
"""Top view of a finished mission (like the paper's Fig. 10): obstacles, each vehicle's flown path from
ground truth, its shortest reference path (dashed), starts and goals. Usage: plot_mission.py OUT_DIR  (reads world.json, ground_truth.csv and
report.json there; writes trajectories.png). Run with Debian's /usr/bin/python3 (it has matplotlib)."""
import csv
import json
import os
import sys

os.environ.setdefault("MPLBACKEND", "Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Circle, Rectangle  # noqa: E402


def main(out_dir):
    with open(os.path.join(out_dir, "world.json")) as f:
        world = json.load(f)
    report = {}
    if os.path.exists(os.path.join(out_dir, "report.json")):
        with open(os.path.join(out_dir, "report.json")) as f:
            report = json.load(f)
    paths = {}
    with open(os.path.join(out_dir, "ground_truth.csv")) as f:
        for row in csv.DictReader(f):
            paths.setdefault(int(row["id"]), ([], []))
            paths[int(row["id"])][0].append(float(row["x"]))
            paths[int(row["id"])][1].append(float(row["y"]))

    lo, hi = world["bounds"]["min"], world["bounds"]["max"]
    width = hi[0] - lo[0]
    height = hi[1] - lo[1]
    fig, ax = plt.subplots(figsize=(min(16, 2 + width / 3), min(12, 1.5 + height / 3)))
    for o in world["obstacles"]:
        c = o["center"]
        if o["type"] == "box":
            s = o["size"]
            ax.add_patch(Rectangle((c[0] - s[0] / 2, c[1] - s[1] / 2), s[0], s[1], color="0.25"))
        else:
            ax.add_patch(Circle((c[0], c[1]), o["radius"], color="0.25"))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, a in enumerate(world["agents"]):
        colour = colours[i % len(colours)]
        xs, ys = paths.get(a["id"], ([], []))
        ax.plot(xs, ys, color=colour, linewidth=1.5, label="agent %d (priority %d)" % (a["id"], a["priority"]))
        if a.get("shortest_path"):  # the report's reference (shortest_path_m), dashed
            ax.plot([p[0] for p in a["shortest_path"]], [p[1] for p in a["shortest_path"]], color=colour,
                    linewidth=0.8, linestyle="--", alpha=0.8)
        ax.plot(a["start"][0], a["start"][1], marker="h", markersize=11, color=colour, markeredgecolor="k")
        ax.plot(a["goal"][0], a["goal"][1], marker="*", markersize=14, color=colour, markeredgecolor="k")
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    title = world["scenario"]
    if report:
        title += "  —  %s, %.1f s sim, collisions %d/%d, min separation %s m, SPL %s" % (
            "success" if report.get("success") else "FAILED", report.get("sim_time_s", 0),
            report["collisions"]["obstacle"], report["collisions"]["inter_agent"],
            "%.2f" % report["min_separation_m"] if report.get("min_separation_m") is not None else "-",
            "%.2f" % report["spl"] if report.get("spl") is not None else "-")
    ax.set_title(title, fontsize=10)
    ax.legend(loc="upper left", fontsize=8)
    ax.grid(True, linewidth=0.3)
    fig.tight_layout()
    out = os.path.join(out_dir, "trajectories.png")
    fig.savefig(out, dpi=110)
    print(out)


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: plot_mission.py OUT_DIR")
    main(sys.argv[1])
