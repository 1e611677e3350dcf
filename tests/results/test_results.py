#!/usr/bin/python3
"""The results harness's own test (ctest: results.TinyHarnessWritesCheckedJson): runs every stage of
scripts/results.py in its --tiny form into a temporary folder and checks what it wrote: the JSON of each stage
(keys, types, finite numbers, counts), the CSV, the plots and the tables. Usage: test_results.py --bin DIR."""
import argparse
import csv
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL: " + what)


def finite(x):
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True)
    args = ap.parse_args()
    out = tempfile.mkdtemp(prefix="skyswarm-results-")
    try:
        run = subprocess.run(["/usr/bin/python3", os.path.join(ROOT, "scripts", "results.py"), "--tiny", "--out", out,
                              "--bin", args.bin], capture_output=True, text=True, timeout=900)
        print(run.stdout[-4000:])
        check(run.returncode == 0, "results.py --tiny exits 0 (got %d): %s" % (run.returncode, run.stderr[-2000:]))
        if run.returncode != 0:
            return 1

        with open(os.path.join(out, "front_end.json")) as f:
            fe = json.load(f)
        check(len(fe["runs"]) + fe["unsolvable_forests"] == 3, "front end: 3 forests tried")
        check(len(fe["runs"]) >= 1, "front end: at least one solvable forest")
        for r in fe["runs"]:
            for mode in ("plain", "priority", "ompl_rrt", "ompl_rrtstar"):
                m = r[mode]
                check(len(m["vehicles"]) == 3, "front end %s: 3 vehicles" % mode)
                for v in m["vehicles"]:
                    check(finite(v["time_ms"]) and v["time_ms"] >= 0, "front end %s: a time" % mode)
                    check(not v["solved"] or (len(v["path"]) >= 2 and v["length_m"] > 0), "front end %s: paths" % mode)
                check(isinstance(m["crossings_inside_r_thr"], int) and m["crossings_inside_r_thr"] >= 0,
                      "front end %s: a crossing count" % mode)

        with open(os.path.join(out, "back_end.json")) as f:
            be = json.load(f)
        modes = {(r["guidance"], r["mode"]) for r in be["runs"]}
        check(modes == {("priority", "usenko"), ("priority", "proposed"), ("straight", "usenko"),
                        ("straight", "proposed")}, "back end: both modes on both guidance sets")
        for r in be["runs"]:
            check(set(r["cost_terms"]) == {"Q_s", "Q_o", "Q_c", "Q_q", "Q_l"}, "back end: every cost term")
            check(finite(r["min_separation_m"]) and r["min_separation_m"] > 0, "back end: a min separation")
            for a in r["agents"]:
                check(a["optimizer_ms"]["count"] > 0 and finite(a["optimizer_ms"]["median"]),
                      "back end: the optimiser ran and was timed")
                check(finite(a["mean_speed_mps"]), "back end: a mean speed")
            if r["mode"] == "usenko":
                check(r["cost_terms"]["Q_c"]["max"] == 0, "usenko has no reciprocal term")
            else:
                check(r["collisions"] == 0 and r["success"], "proposed flies the head-on without a collision")

        with open(os.path.join(out, "suite.json")) as f:
            suite = json.load(f)
        check(len(suite["missions"]) == 1, "suite: one mission")
        m = suite["missions"][0]
        check(m["success"] is True and m["vehicles"] == 3, "suite: the tiny circle succeeds with 3 vehicles")
        check(m["obstacle_collisions"] == 0 and m["inter_agent_collisions"] == 0, "suite: no collision")
        check(finite(m["min_separation_m"]) and finite(m["spl"]) and finite(m["wall_time_s"]), "suite: the numbers")
        check(finite(m["agent_cpu_s_mean"]) and m["agent_cpu_s_mean"] > 0, "suite: the agents' CPU was sampled")
        with open(os.path.join(out, "suite.csv")) as f:
            rows = list(csv.DictReader(f))
        check(len(rows) == 1 and rows[0]["scenario"] == m["scenario"], "suite.csv: one row per mission")

        with open(os.path.join(out, "scale.json")) as f:
            scale = json.load(f)
        check(len(scale["runs"]) == 1 and scale["runs"][0]["clock"] == "lockstep", "scale: one lockstep run")
        check(finite(scale["runs"][0]["wall_per_sim_s"]), "scale: wall time per sim second")
        run = scale["runs"][0]
        check(finite(run["start_s"]) and run["start_s"] >= 0 and
              abs(run["start_s"] + run["run_wall_time_s"] - run["wall_time_s"]) < 1e-6,
              "scale: the wait for agents apart from the run")
        parts = [run[k + "_wall_s"] for k in ("world", "answers_scan_ticks", "answers_other_ticks")]
        check(all(finite(p) and p >= 0 for p in parts) and 0.8 * run["run_wall_time_s"] < sum(parts) <=
              run["run_wall_time_s"], "scale: the lockstep run's wall time split into the world's and the answers'")

        with open(os.path.join(out, "results.json")) as f:
            results = json.load(f)
        check(all(k in results for k in ("machine", "command", "front", "back", "suite", "scale", "plots")),
              "results.json: every stage, the machine and the command")
        check(results["machine"]["cores"] >= 1, "results.json: the machine")
        for png in results["plots"]:
            path = os.path.join(out, png)
            check(os.path.exists(path) and os.path.getsize(path) > 1000, "plot %s written" % png)
        check(len(results["plots"]) >= 5, "plots: Fig. 7, Fig. 8, suite, one mission, scaling")
        with open(os.path.join(out, "tables.md")) as f:
            tables = f.read()
        for title in ("Fig. 7", "Table 1", "Suite", "Scaling", "Machine:"):
            check(title in tables, "tables.md has %s" % title)

        # A bad stage name is refused with a clear message and a non-zero exit.
        bad = subprocess.run(["/usr/bin/python3", os.path.join(ROOT, "scripts", "results.py"), "--stages", "fronts",
                              "--out", out, "--bin", args.bin], capture_output=True, text=True)
        check(bad.returncode != 0 and "unknown stage" in bad.stderr, "an unknown stage is refused")
    finally:
        shutil.rmtree(out, ignore_errors=True)
    print("%d failures" % len(failures))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
