#!/usr/bin/python3
"""One agent's planning at one tick, from `swarm-agent --replay FILE --id K --dump-tick T` (tick-agent-K.json).
Left: top view with the cells the agent knew to be occupied, the front end's RRT tree and the path it found,
the guidance shared with peers, the min-snap polynomial, the optimiser's start and result, and the peers'
paths and trajectories. Right: the optimiser's cost at every evaluation, and its weighted cost terms at the
result. Usage: plot_tick.py TICK.json [OUT.png]  (default: TICK.png next to it). Run with Debian's
/usr/bin/python3 (it has matplotlib)."""
import json
import os
import sys

os.environ.setdefault("MPLBACKEND", "Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402


def xy(points):
    return [p[0] for p in points], [p[1] for p in points]


def curve(samples):
    """[t, x, y, z] samples -> x, y."""
    return [s[1] for s in samples], [s[2] for s in samples]


def main(path, out):
    with open(path) as f:
        d = json.load(f)
    fig, (ax, cost_ax) = plt.subplots(1, 2, figsize=(15, 7), gridspec_kw={"width_ratios": [2, 1]})
    cell = d["grid"]["cell"]
    for c in d["grid"]["occupied"]:
        ax.add_patch(Rectangle((c[0] - cell / 2, c[1] - cell / 2), cell, cell, color="0.3", lw=0))
    fe = d["front_end"]
    nodes, parents = fe["tree"]["nodes"], fe["tree"]["parents"]
    edges = [(nodes[i], nodes[p]) for i, p in enumerate(parents) if p >= 0]
    if edges:
        ax.add_collection(LineCollection(edges, colors="tab:olive", linewidths=0.4, alpha=0.6,
                                         label=f"RRT tree at t = {fe['time']:.2f} s ({len(nodes)} nodes)"))
    if fe["path"]:
        ax.plot(*xy(fe["path"]), "o-", color="tab:green", lw=1.5, ms=3, label=f"front-end path ({fe['status']})")
    if d["guidance"]:
        ax.plot(*xy(d["guidance"]), "--", color="k", lw=1, label="guidance (shared path)")
    be = d["back_end"]
    if be["min_snap"]:
        ax.plot(*curve(be["min_snap"]), color="tab:purple", lw=1, label="min-snap polynomial")
    opt = be["optimizer"]
    ax.plot(*curve(opt["initial"]), ":", color="tab:blue", lw=1.5, label="optimiser start")
    ax.plot(*curve(opt["result"]), color="tab:red", lw=2, label="optimiser result" + ("" if be["safe"] else " (refused)"))
    ax.plot(*xy(opt["control_points"]), "x", color="tab:red", ms=4)
    for p in d["peers"]:
        colour = "tab:orange" if p["live"] else "0.5"
        ax.plot(p["position"][0], p["position"][1], "s", color=colour)
        ax.annotate(f"agent {p['id']}", p["position"][:2], textcoords="offset points", xytext=(4, 4), fontsize=8)
        if "trajectory" in p:
            ax.plot(*curve(p["trajectory"]), color=colour, lw=1)
        if "path" in p:
            ax.plot(*xy(p["path"]), "--", color=colour, lw=0.6)
    ax.plot(d["position"][0], d["position"][1], "o", color="tab:red", ms=8, label=f"agent {d['agent']}")
    # Centre on the planning: the agent, its path and its result, with a margin.
    xs, ys = curve(opt["result"])
    xs += [d["position"][0]] + [p[0] for p in fe["path"]]
    ys += [d["position"][1]] + [p[1] for p in fe["path"]]
    margin = 3.0
    ax.set_xlim(min(xs) - margin, max(xs) + margin)
    ax.set_ylim(min(ys) - margin, max(ys) + margin)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"agent {d['agent']}, tick {d['tick']} (t = {d['time']:.2f} s): {be['detail']}", fontsize=9)
    ax.legend(fontsize=7, loc="best")

    costs = opt["evaluation_costs"]
    if costs:
        # (an evaluation whose cost was not finite is null in the JSON)
        cost_ax.semilogy(range(1, len(costs) + 1), [max(c, 1e-12) if c is not None else float("nan") for c in costs],
                         ".-")
    cost_ax.set_xlabel("evaluation")
    cost_ax.set_ylabel("cost")
    terms = opt["terms"]
    text = "\n".join(f"{k}: {v:.4g}" for k, v in terms.items())
    cost_ax.text(0.98, 0.98, f"start {opt['initial_cost']:.4g}\nresult {opt['cost']:.4g}\n\n{text}\n\n{opt['message']}",
                 transform=cost_ax.transAxes, ha="right", va="top", fontsize=8, family="monospace")
    cost_ax.set_title(f"optimiser: {opt['evaluations']} evaluations", fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(out)


if __name__ == "__main__":
    if len(sys.argv) not in (2, 3):
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2] if len(sys.argv) == 3 else os.path.splitext(sys.argv[1])[0] + ".png")
