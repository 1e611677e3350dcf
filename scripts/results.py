#!/usr/bin/python3
"""skyswarm's results: the paper's comparisons, a suite of seeded random missions and the scaling runs, with
tables and plots. `scripts/swarm results [ARGS]` builds first and calls this; run with Debian's /usr/bin/python3
(it has matplotlib and numpy).

Stages (all by default; --stages picks some):
  front  Fig. 7: plain RRT, priority-based RRT, OMPL RRT and RRT* one-shot on the paper's map (results_front_end)
  back   Table 1: usenko against proposed on frozen guidance paths, head-on and transition (results_back_end)
  suite  >= 50 seeded random scenarios (forests, swaps, crossings, antipodal circles; 3-16 vehicles) flown whole
         by swarm-launch in lockstep; every report.json collected
  scale  antipodal circles of 3, 8, 16 and 32 vehicles in lockstep, and 16 in realtime: wall time per sim second,
         failsafes, CPU and memory per process (sampled from /proc)
  plots  PNG figures from the stages' JSON
Writes out/results/ (or --out): front_end.json, back_end.json, suite.json + suite.csv, scale.json + scale.csv,
tables.md (what the README carries), *.png, and results.json (everything the tables come from, with the
machine and the command). --tiny runs a minute-long version of every stage (the harness's own test).
"""
import argparse
import csv
import json
import math
import os
import platform
import random
import signal
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def log(msg):
    print(msg, flush=True)


def quantile(values, q):
    v = sorted(x for x in values if x is not None)
    if not v:
        return None
    return v[min(len(v) - 1, int(q * (len(v) - 1) + 0.5))]


def mean(values):
    v = [x for x in values if x is not None]
    return sum(v) / len(v) if v else None


def fmt(x, digits=2):
    if x is None:
        return "-"
    if isinstance(x, float) and (math.isinf(x) or math.isnan(x)):
        return "-"
    return ("%." + str(digits) + "f") % x


def machine():
    cpu = "unknown"
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    mem_kb = 0
    try:
        with open("/proc/meminfo") as f:
            mem_kb = int(f.readline().split()[1])
    except (OSError, ValueError, IndexError):
        pass
    commit = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"], capture_output=True, text=True)
    return {"cpu": cpu, "cores": os.cpu_count(), "memory_gib": round(mem_kb / 2**20, 1),
            "kernel": platform.release(), "commit": commit.stdout.strip() or "unknown",
            "date": time.strftime("%Y-%m-%d")}


# ---------------------------------------------------------------------------------------------------------------
# Fig. 7 and Table 1: the C++ harnesses write the JSON; here only the summaries.

def run_front(args, out):
    path = os.path.join(out, "front_end.json")
    seeds = 3 if args.tiny else args.seeds
    log("==> front end (Fig. 7): %d forests" % seeds)
    subprocess.run([os.path.join(args.bin, "results_front_end"), "--seeds", str(seeds), "--out", path], check=True)
    with open(path) as f:
        data = json.load(f)
    rows = []
    for mode in ("plain", "priority", "ompl_rrt", "ompl_rrtstar"):
        times, lengths, inside, anywhere, dist, solved, vehicles = [], [], 0, 0, [], 0, 0
        for run in data["runs"]:
            r = run[mode]
            inside += r["crossings_inside_r_thr"]
            anywhere += r["crossings_anywhere"]
            if r["min_distance_inside_r_thr_m"] >= 0:
                dist.append(r["min_distance_inside_r_thr_m"])
            for v in r["vehicles"]:
                vehicles += 1
                times.append(v["time_ms"])
                if v["solved"]:
                    solved += 1
                    lengths.append(v["length_m"])
        n = max(1, len(data["runs"]))
        rows.append({"mode": mode, "forests": len(data["runs"]), "solved": solved / max(1, vehicles),
                     "time_ms_median": quantile(times, 0.5), "time_ms_p99": quantile(times, 0.99),
                     "length_m_median": quantile(lengths, 0.5),
                     "crossings_inside_r_thr_per_forest": inside / n, "crossings_anywhere_per_forest": anywhere / n,
                     "min_distance_inside_r_thr_m_median": quantile(dist, 0.5)})
    return {"summary": rows, "map": data["map"], "budget_ms": data["budget_ms"],
            "unsolvable_forests": data["unsolvable_forests"]}


def run_back(args, out):
    path = os.path.join(out, "back_end.json")
    scenarios = ["head-on-2"] if args.tiny else ["head-on-2", "transition-4"]
    log("==> back end (Table 1): %s, usenko and proposed, frozen guidance" % ", ".join(scenarios))
    cmd = [os.path.join(args.bin, "results_back_end"), "--out", path]
    for s in scenarios:
        cmd += ["--scenario", os.path.join(ROOT, "scripts", "scenarios", s + ".yaml")]
    if args.tiny:
        cmd += ["--timeout", "30"]
    subprocess.run(cmd, check=True)
    with open(path) as f:
        data = json.load(f)
    rows = []
    for r in data["runs"]:
        row = {"scenario": r["scenario"], "guidance": r["guidance"], "mode": r["mode"], "success": r["success"],
               "collisions": r["collisions"], "min_separation_m": r["min_separation_m"],
               "sim_time_s": r["sim_time_s"],
               "optimizer_ms": [a["optimizer_ms"].get("median") for a in r["agents"]],
               "optimizer_ms_mean": mean([a["optimizer_ms"].get("mean") for a in r["agents"]]),
               "replan_ms_mean": mean([a["replan_ms"].get("mean") for a in r["agents"]]),
               "mean_speed_mps": mean([a["mean_speed_mps"] for a in r["agents"]]),
               "total_cost_mean": r["total_cost"].get("mean")}
        for k, v in r["cost_terms"].items():
            row[k] = v.get("mean")
        rows.append(row)
    return {"summary": rows}


# ---------------------------------------------------------------------------------------------------------------
# Scenarios: generated from a seed, written as the user's YAML.

def agent_line(i, start, goal, z=1.2):
    return "  - {id: %d, priority: %d, start: [%.3f, %.3f, %.1f], goal: [%.3f, %.3f, %.1f]}" % (
        i, i, start[0], start[1], z, goal[0], goal[1], z)


def scenario_text(name, seed, bounds, agents, timeout, forest=None):
    lines = ["# generated by scripts/results.py", "name: %s" % name, "seed: %d" % seed, "world:",
             "  bounds: {min: [%.1f, %.1f, 0], max: [%.1f, %.1f, %.1f]}" % tuple(bounds)]
    if len(agents) > 16:  # a large swarm takes minutes to discover itself on two cores
        lines.append("  start_timeout_s: 600")
    if forest:
        lines.append("  forest: {count: %d, min: [%.1f, %.1f], max: [%.1f, %.1f], radius: [0.3, 0.6], "
                     "height: [3, 5]}" % forest)
    lines.append("agents:")
    lines += [agent_line(i + 1, s, g) for i, (s, g) in enumerate(agents)]
    lines.append("mission: {timeout_s: %d, goal_tolerance_m: 0.5}" % timeout)
    return "\n".join(lines) + "\n"


def circle(n, seed, timeout=None):
    r = max(6.0, 0.75 * n)
    agents = []
    for i in range(n):
        a = 2 * math.pi * i / n
        agents.append(((r * math.cos(a), r * math.sin(a)), (-r * math.cos(a), -r * math.sin(a))))
    b = r + 3
    return scenario_text("circle-%d-s%d" % (n, seed), seed, (-b, -b, b, b, 4), agents,
                         timeout or int(60 + 6 * n))


def forest(n, seed, trees):
    ys = [-(n - 1) * 1.5 + 3.0 * i for i in range(n)]
    rng = random.Random(seed)
    goals = ys[:]
    rng.shuffle(goals)
    agents = [((0.0, y), (40.0, g)) for y, g in zip(ys, goals)]
    return scenario_text("forest-%d-t%d-s%d" % (n, trees, seed), seed, (-2, -12, 42, 12, 5), agents, 150,
                         (trees, 5, -10, 35, 10))


def swap(n, seed):
    half = n // 2
    ys = [-(half - 1) * 1.5 + 3.0 * i for i in range(half)]
    agents = [((0.0, y), (16.0, y)) for y in ys] + [((16.0, y), (0.0, y)) for y in ys]
    return scenario_text("swap-%d-s%d" % (n, seed), seed, (-3, -12, 19, 12, 4), agents, 120,
                         (6, 5, -6, 11, 6))


def crossing(n, seed):
    half = n // 2
    off = [-(half - 1) * 1.25 + 2.5 * i for i in range(half)]
    agents = [((-10.0, o), (10.0, o)) for o in off] + [((o, -10.0), (o, 10.0)) for o in off[: n - half]]
    if n - half > half:
        agents.append(((off[-1] + 2.5, -10.0), (off[-1] + 2.5, 10.0)))
    return scenario_text("crossing-%d-s%d" % (n, seed), seed, (-13, -13, 13, 13, 4), agents, 120)


def suite_scenarios(tiny):
    """(name, yaml) of the suite: 20 forests of 3-6 vehicles and 20-70 trunks, 10 swaps of 4-8, 10 crossings of
    6-10, 10 circles of 3-16. Seeds fixed: the suite replays."""
    if tiny:
        return [("circle-3-s1", circle(3, 1, timeout=40))]
    out = []
    for k in range(20):
        n, trees, seed = 3 + k % 4, 20 + (k * 7) % 51, 1000 + k
        out.append(forest(n, seed, trees))
    for k in range(10):
        out.append(swap(4 + 2 * (k % 3), 2000 + k))
    for k in range(10):
        out.append(crossing(6 + 2 * (k % 3), 3000 + k))
    for k, n in enumerate([3, 4, 5, 6, 8, 8, 10, 12, 14, 16]):
        out.append(circle(n, 4000 + k))
    return [(text.split("name: ", 1)[1].split("\n", 1)[0], text) for text in out]


# ---------------------------------------------------------------------------------------------------------------
# Missions: swarm-launch as a child, its process tree sampled from /proc.

def proc_children():
    """{pid: (ppid, comm)} of every process."""
    table = {}
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            with open("/proc/%s/stat" % d) as f:
                s = f.read()
            comm = s[s.index("(") + 1: s.rindex(")")]
            rest = s[s.rindex(")") + 2:].split()
            table[int(d)] = (int(rest[1]), comm, rest)
        except (OSError, ValueError):
            continue
    return table


def sample_tree(root, procs):
    """Adds CPU seconds and RSS of every process under `root` to procs[pid] = {comm, cpu_s, rss_mib}."""
    table = proc_children()
    tick = os.sysconf("SC_CLK_TCK")
    under, frontier = set(), {root}
    while frontier:
        under |= frontier
        frontier = {p for p, (pp, _, _) in table.items() if pp in frontier and p not in under}
    for pid in under:
        if pid == root or pid not in table:
            continue
        _, comm, rest = table[pid]
        cpu = (int(rest[11]) + int(rest[12])) / tick
        rss = 0.0
        try:
            with open("/proc/%d/statm" % pid) as f:
                rss = int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20
        except (OSError, ValueError, IndexError):
            pass
        p = procs.setdefault(pid, {"comm": comm, "cpu_s": 0.0, "rss_mib": 0.0})
        p["cpu_s"] = max(p["cpu_s"], cpu)
        p["rss_mib"] = max(p["rss_mib"], rss)


def fly(args, scenario_file, out_dir, clock="lockstep", wall_limit=900):
    """Runs one mission; returns its report (or a failure record) with the process tree's CPU and memory."""
    os.makedirs(out_dir, exist_ok=True)
    cmd = [os.path.join(args.bin, "swarm-launch"), scenario_file, "--out", out_dir, "--no-plot", "--clock", clock]
    procs = {}
    t0 = time.monotonic()
    with open(os.path.join(out_dir, "launch.log"), "w") as logf:
        p = subprocess.Popen(cmd, stdout=logf, stderr=subprocess.STDOUT, start_new_session=True)
        hung = False
        while p.poll() is None:
            sample_tree(p.pid, procs)
            if time.monotonic() - t0 > wall_limit:
                hung = True
                os.killpg(p.pid, signal.SIGTERM)
                try:
                    p.wait(20)
                except subprocess.TimeoutExpired:
                    os.killpg(p.pid, signal.SIGKILL)
                    p.wait()
                break
            time.sleep(0.5)
    wall = time.monotonic() - t0
    report_file = os.path.join(out_dir, "report.json")
    if os.path.exists(report_file) and not hung:
        with open(report_file) as f:
            report = json.load(f)
    else:
        report = {"success": False, "end_reason": "no report: %s" % (
            "killed after %d s of wall time" % wall_limit if hung else "swarm-launch exited %s" % p.returncode)}
    report["exit_status"] = p.returncode
    report["harness_wall_s"] = wall
    agents = [v for v in procs.values() if v["comm"].startswith("swarm-agent")]
    world = [v for v in procs.values() if v["comm"].startswith("swarm-world")]
    report["processes"] = {
        "agent_cpu_s_mean": mean([a["cpu_s"] for a in agents]),
        "agent_rss_mib_max": max([a["rss_mib"] for a in agents], default=None),
        "world_cpu_s": world[0]["cpu_s"] if world else None,
        "world_rss_mib": world[0]["rss_mib"] if world else None}
    return report


def summarise_mission(name, r):
    agents = r.get("agents", [])
    stamps = [a.get("time_to_goal_s") for a in agents]
    return {"scenario": name, "vehicles": len(agents), "success": bool(r.get("success")),
            "exit_status": r.get("exit_status"), "end_reason": r.get("end_reason"),
            "obstacle_collisions": r.get("collisions", {}).get("obstacle"),
            "inter_agent_collisions": r.get("collisions", {}).get("inter_agent"),
            "min_separation_m": r.get("min_separation_m"), "spl": r.get("spl"),
            "path_efficiency_mean": mean([a.get("path_efficiency") for a in agents]),
            "time_to_goal_s_max": max([s for s in stamps if s is not None], default=None),
            "sim_time_s": r.get("sim_time_s"), "wall_time_s": r.get("wall_time_s"),
            "run_wall_time_s": r.get("run_wall_time_s"),
            # Lockstep: the running wall time split into the world's share and the waits for the answers.
            **{"%s_wall_s" % k: ((r.get("lockstep_tick_wall_ms") or {}).get(k) or {}).get("total", 0) / 1e3
               if r.get("lockstep_tick_wall_ms") else None
               for k in ("world", "answers_scan_ticks", "answers_other_ticks")},
            "failsafe_vehicles": sum(1 for a in agents if a.get("final_state") == "failsafe"),
            "lost_agents": len(r.get("lost_agents") or []),
            "mapping_ms_median": r.get("planning", {}).get("mapping_ms", {}).get("median"),
            "frontend_ms_median": r.get("planning", {}).get("frontend_ms", {}).get("median"),
            "frontend_ms_p99": r.get("planning", {}).get("frontend_ms", {}).get("p99"),
            "backend_ms_median": r.get("planning", {}).get("backend_ms", {}).get("median"),
            "backend_ms_p99": r.get("planning", {}).get("backend_ms", {}).get("p99"),
            **{k: v for k, v in r.get("processes", {}).items()}}


def write_csv(path, rows):
    if not rows:
        return
    keys = list(rows[0].keys())
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: r.get(k) for k in keys})


def run_suite(args, out):
    scenarios = suite_scenarios(args.tiny)
    folder = os.path.join(out, "suite")
    os.makedirs(os.path.join(folder, "scenarios"), exist_ok=True)
    log("==> suite: %d seeded scenarios in lockstep" % len(scenarios))
    rows = []
    for k, (name, text) in enumerate(scenarios):
        path = os.path.join(folder, "scenarios", name + ".yaml")
        with open(path, "w") as f:
            f.write(text)
        r = fly(args, path, os.path.join(folder, name), wall_limit=args.wall_limit)
        row = summarise_mission(name, r)
        rows.append(row)
        log("  [%d/%d] %-22s %s  %5s s sim in %5s s wall, min separation %s m, SPL %s" % (
            k + 1, len(scenarios), name, "SUCCESS" if row["success"] else "FAILED (%s)" % row["end_reason"],
            fmt(row["sim_time_s"], 1), fmt(row["wall_time_s"], 1), fmt(row["min_separation_m"]), fmt(row["spl"])))
    write_csv(os.path.join(out, "suite.csv"), rows)
    with open(os.path.join(out, "suite.json"), "w") as f:
        json.dump({"missions": rows}, f, indent=1)
    return {"missions": rows}


def scale_runs(args):
    if args.scale:
        runs = []
        for item in args.scale.split(","):
            n, _, clock = item.partition(":")
            if not n.isdigit() or int(n) < 1 or clock not in ("", "lockstep", "realtime"):
                sys.exit("results: --scale wants N[:lockstep|realtime],... (got '%s')" % item)
            runs.append((int(n), clock or "lockstep"))
        return runs
    if args.tiny:
        return [(3, "lockstep")]
    return [(3, "lockstep"), (8, "lockstep"), (16, "lockstep"), (32, "lockstep"), (3, "realtime"), (8, "realtime"),
            (16, "realtime")]


def run_scale(args, out, previous=None):
    runs = scale_runs(args)
    folder = os.path.join(out, "scale")
    os.makedirs(folder, exist_ok=True)
    log("==> scale: %s" % ", ".join("%d %s" % r for r in runs))
    rows = []
    for n, clock in runs:
        name = "circle-%d" % n
        path = os.path.join(folder, name + ".yaml")
        with open(path, "w") as f:
            f.write(circle(n, 500 + n, timeout=40 if args.tiny else None).replace(
                "name: circle-%d-s%d" % (n, 500 + n), "name: " + name))
        r = fly(args, path, os.path.join(folder, "%s-%s" % (name, clock)), clock=clock,
                wall_limit=max(args.wall_limit, 3600 if n >= 32 else 0))
        row = summarise_mission(name, r)
        row["clock"] = clock
        # The rate while the mission runs; the wait for the agents to discover each other and join is its own
        # column (start s).
        sim, wall = row["sim_time_s"], row["run_wall_time_s"] or row["wall_time_s"]
        row["wall_per_sim_s"] = wall / sim if sim and wall else None
        row["realtime_factor"] = sim / wall if sim and wall else None
        row["start_s"] = row["wall_time_s"] - row["run_wall_time_s"] if row["wall_time_s"] and row[
            "run_wall_time_s"] else None
        rows.append(row)
        log("  %2d vehicles %-8s %s  %s s sim in %s s wall (%sx real time), failsafes %d, agent CPU %s s, "
            "RSS %s MiB, world CPU %s s" % (
                n, clock, "SUCCESS" if row["success"] else "FAILED (%s)" % row["end_reason"], fmt(sim, 1),
                fmt(wall, 1), fmt(row["realtime_factor"]), row["failsafe_vehicles"],
                fmt(row.get("agent_cpu_s_mean"), 1), fmt(row.get("agent_rss_mib_max"), 0),
                fmt(row.get("world_cpu_s"), 1)))
    if args.scale and previous:  # --scale re-runs some: the others keep their last results
        redone = {(r["vehicles"] or int(r["scenario"].split("-")[1]), r["clock"]) for r in rows}
        kept = [r for r in previous["runs"]
                if (r["vehicles"] or int(r["scenario"].split("-")[1]), r["clock"]) not in redone]
        rows = sorted(kept + rows, key=lambda r: (r["clock"], r["vehicles"] or int(r["scenario"].split("-")[1])))
    write_csv(os.path.join(out, "scale.csv"), rows)
    with open(os.path.join(out, "scale.json"), "w") as f:
        json.dump({"runs": rows}, f, indent=1)
    return {"runs": rows}


# ---------------------------------------------------------------------------------------------------------------
# Tables (markdown: printed and written to tables.md) and plots.

def md_table(header, rows):
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


def tables(results):
    parts = []
    m = results["machine"]
    parts.append("Machine: %s, %s cores, %s GiB; commit %s, %s. Command: `%s`." % (
        m["cpu"], m["cores"], m["memory_gib"], m["commit"], m["date"], results["command"]))
    if "front" in results:
        f = results["front"]
        names = {"plain": "plain RRT (ours)", "priority": "priority-based RRT (ours)", "ompl_rrt": "OMPL RRT",
                 "ompl_rrtstar": "OMPL RRT* (%g ms)" % f["budget_ms"]}
        parts.append("**Fig. 7, front end**: %d forests (%d unsolvable skipped), 3 vehicles, one-shot, %g m grid.\n\n"
                     % (f["summary"][0]["forests"], f["unsolvable_forests"], f["map"]["cell_m"]) + md_table(
            ["planner", "solved", "search ms median", "p99", "path m median", "crossings in r_thr / forest",
             "crossings anywhere / forest", "closest to a higher path in r_thr, m (median)"],
            [[names[r["mode"]], fmt(r["solved"]), fmt(r["time_ms_median"]), fmt(r["time_ms_p99"]),
              fmt(r["length_m_median"], 1), fmt(r["crossings_inside_r_thr_per_forest"]),
              fmt(r["crossings_anywhere_per_forest"]), fmt(r["min_distance_inside_r_thr_m_median"])]
             for r in f["summary"]]))
    if "back" in results:
        parts.append("**Table 1, back end** (frozen guidance; no emergency brake, no separation check, no peer "
                     "margin; a run ends at its first collision).\n\n" + md_table(
            ["scenario", "guidance", "back end", "optimiser ms per vehicle (median)", "optimiser ms mean",
             "replan ms mean", "Q_s", "Q_o", "Q_c", "Q_q", "Q_l", "total cost", "mean speed m/s",
             "min separation m", "collisions"],
            [[r["scenario"], r["guidance"], r["mode"], " / ".join(fmt(x, 3) for x in r["optimizer_ms"]),
              fmt(r["optimizer_ms_mean"], 3), fmt(r["replan_ms_mean"], 3), fmt(r.get("Q_s")), fmt(r.get("Q_o")),
              fmt(r.get("Q_c")), fmt(r.get("Q_q")), fmt(r.get("Q_l")), fmt(r["total_cost_mean"]),
              fmt(r["mean_speed_mps"]), fmt(r["min_separation_m"]), r["collisions"]]
             for r in results["back"]["summary"]]))
    if "suite" in results:
        ms = results["suite"]["missions"]
        kinds = {}
        for r in ms:
            kinds.setdefault(r["scenario"].split("-")[0], []).append(r)
        rows = []
        for kind, rs in list(kinds.items()) + [("all", ms)]:
            ok = [r for r in rs if r["success"]]
            rows.append([kind, len(rs), "%d-%d" % (min(r["vehicles"] for r in rs), max(r["vehicles"] for r in rs)),
                         "%d/%d" % (len(ok), len(rs)),
                         sum((r["obstacle_collisions"] or 0) + (r["inter_agent_collisions"] or 0) for r in rs),
                         fmt(min([r["min_separation_m"] for r in rs if r["min_separation_m"] is not None],
                                 default=None)),
                         fmt(quantile([r["min_separation_m"] for r in rs], 0.5)),
                         fmt(mean([r["spl"] for r in rs])), fmt(mean([r["path_efficiency_mean"] for r in ok])),
                         fmt(quantile([r["time_to_goal_s_max"] for r in ok], 0.5), 1),
                         fmt(quantile([r["mapping_ms_median"] for r in rs], 0.5)),
                         fmt(quantile([r["frontend_ms_median"] for r in rs], 0.5)),
                         fmt(quantile([r["backend_ms_median"] for r in rs], 0.5)),
                         fmt(mean([r["wall_time_s"] / r["sim_time_s"] for r in rs
                                   if r["wall_time_s"] and r["sim_time_s"]]))])
        parts.append("**Suite**: seeded random scenarios in lockstep.\n\n" + md_table(
            ["kind", "missions", "vehicles", "success", "collisions", "min separation m (worst)",
             "min separation m (median)", "SPL mean", "path efficiency mean", "time to goal s (median)",
             "mapping ms", "front end ms", "back end ms", "wall s per sim s"], rows))
        failed = [r for r in ms if not r["success"]]
        if failed:
            parts.append("Failed missions: " + "; ".join("%s (%s)" % (r["scenario"], r["end_reason"])
                                                         for r in failed) + ".")
    if "scale" in results:
        parts.append("**Scaling**: antipodal circles.\n\n" + md_table(
            ["vehicles", "clock", "result", "sim s", "start s", "wall s", "x real time", "failsafe vehicles",
             "collisions", "min separation m", "agent CPU s (mean)", "agent RSS MiB (max)", "world CPU s",
             "world RSS MiB", "mapping ms median", "world / scan-tick / other-tick wall s"],
            [[r["vehicles"] or int(r["scenario"].split("-")[1]), r["clock"],
              "success" if r["success"] else "FAILED: %s" % r["end_reason"],
              fmt(r["sim_time_s"], 1), fmt(r.get("start_s"), 1), fmt(r.get("run_wall_time_s") or r["wall_time_s"], 1),
              fmt(r["realtime_factor"]), r["failsafe_vehicles"],
              (r["obstacle_collisions"] or 0) + (r["inter_agent_collisions"] or 0), fmt(r["min_separation_m"]),
              fmt(r.get("agent_cpu_s_mean"), 1), fmt(r.get("agent_rss_mib_max"), 0), fmt(r.get("world_cpu_s"), 1),
              fmt(r.get("world_rss_mib"), 0), fmt(r["mapping_ms_median"]),
              " / ".join(fmt(r.get(k + "_wall_s"), 1) for k in ("world", "answers_scan_ticks", "answers_other_ticks"))
              if r.get("world_wall_s") is not None else "-"] for r in results["scale"]["runs"]]))
    return "\n\n".join(parts) + "\n"


def read_ground_truth(folder):
    tracks = {}
    path = os.path.join(folder, "ground_truth.csv")
    if not os.path.exists(path):
        return tracks
    with open(path) as f:
        for row in csv.DictReader(f):
            tracks.setdefault(int(row["id"]), []).append((float(row["t"]), float(row["x"]), float(row["y"]),
                                                          float(row["z"])))
    return tracks


def plots(results, out):
    os.environ.setdefault("MPLBACKEND", "Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    from matplotlib.patches import Circle
    written = []

    def save(fig, name):
        fig.tight_layout()
        fig.savefig(os.path.join(out, name), dpi=100)
        plt.close(fig)
        written.append(name)

    fe_file = os.path.join(out, "front_end.json")
    if os.path.exists(fe_file):
        with open(fe_file) as f:
            fe = json.load(f)
        run = fe["runs"][0]
        fig, axes = plt.subplots(1, 2, figsize=(14, 4.6))
        for ax, mode, title in zip(axes, ("plain", "priority"), ("a: plain RRT", "b: priority-based RRT")):
            for o in fe["first_forest_obstacles"]:
                ax.add_patch(Circle((o["x"], o["y"]), o["radius"], color="0.3"))
            for i, v in enumerate(run[mode]["vehicles"]):
                if v["path"]:
                    ax.plot([p[0] for p in v["path"]], [p[1] for p in v["path"]], label="UAV%d" % (i + 1))
                s = fe["starts"][i]
                ax.add_patch(Circle((s[0], s[1]), fe["r_thr_m"], fill=False, linestyle=":", color="C%d" % i))
            ax.set_xlim(fe["map"]["min"][0], fe["map"]["max"][0])
            ax.set_ylim(fe["map"]["min"][1], fe["map"]["max"][1])
            ax.set_xticks(np.arange(fe["map"]["min"][0], fe["map"]["max"][0] + 1, 4))
            ax.set_yticks(np.arange(fe["map"]["min"][1], fe["map"]["max"][1] + 1, 4))
            ax.grid(True, linewidth=0.3)
            ax.set_aspect("equal")
            ax.set_title("%s (forest %d): %d crossings inside r_thr" % (title, run["seed"],
                                                                       run[mode]["crossings_inside_r_thr"]))
            ax.legend(fontsize=8, loc="upper left")
        save(fig, "fig7_front_end.png")
        fig, ax = plt.subplots(figsize=(7, 4))
        for mode in ("plain", "priority", "ompl_rrt", "ompl_rrtstar"):
            ax.hist([v["time_ms"] for r in fe["runs"] for v in r[mode]["vehicles"]], bins=40, histtype="step",
                    label=mode)
        ax.set_xlabel("search time per vehicle [ms]")
        ax.set_ylabel("searches")
        ax.legend()
        save(fig, "front_end_latency.png")

    be_file = os.path.join(out, "back_end.json")
    if os.path.exists(be_file):
        with open(be_file) as f:
            be = json.load(f)
        for scen in sorted({r["scenario"] for r in be["runs"]}):
            runs = [r for r in be["runs"] if r["scenario"] == scen and r["guidance"] == "straight"] or \
                   [r for r in be["runs"] if r["scenario"] == scen]
            fig, axes = plt.subplots(2, len(runs) + 1, figsize=(5 * (len(runs) + 1), 8))
            for col, r in enumerate(runs):
                ax, side = axes[0][col], axes[1][col]
                for o in r["obstacles"]:
                    ax.add_patch(Circle((o["x"], o["y"]), o["radius"], color="0.3"))
                for k, (aid, tr) in enumerate(sorted(r["tracks"].items())):
                    tr = np.array(tr)
                    g = np.array(r["agents"][k]["guidance"])
                    ax.plot(g[:, 0], g[:, 1], color="r", linewidth=0.6, linestyle="--")
                    ax.plot(tr[:, 1], tr[:, 2], label="agent %s" % aid)
                    side.plot(tr[:, 1], tr[:, 3], label="agent %s" % aid)
                ax.set_aspect("equal", adjustable="datalim")
                ax.grid(True, linewidth=0.3)
                ax.set_title("%s, %s: min sep %.2f m, %d collisions" % (r["mode"], r["guidance"],
                                                                       r["min_separation_m"], r["collisions"]))
                side.set_xlabel("x [m]")
                side.set_ylabel("z [m]")
                side.grid(True, linewidth=0.3)
                ax.legend(fontsize=7)
            ax = axes[0][-1]
            for r in runs:
                tr = [np.array(t) for _, t in sorted(r["tracks"].items())]
                n = min(len(t) for t in tr)
                sep = [min(np.linalg.norm(tr[i][k, 1:4] - tr[j][k, 1:4]) for i in range(len(tr))
                           for j in range(i + 1, len(tr))) for k in range(n)]
                ax.plot(tr[0][:n, 0], sep, label=r["mode"])
            ax.axhline(be["runs"][0]["d_uav_m"], color="k", linestyle=":", label="d_uav")
            ax.set_xlabel("t [s]")
            ax.set_ylabel("min separation [m]")
            ax.legend()
            ax = axes[1][-1]
            for r in runs:
                for aid, t in sorted(r["tracks"].items()):
                    t = np.array(t)
                    ax.plot(t[:, 0], t[:, 4], label="%s agent %s" % (r["mode"], aid),
                            linestyle="-" if r["mode"] == "proposed" else "--")
            ax.set_xlabel("t [s]")
            ax.set_ylabel("speed [m/s]")
            ax.legend(fontsize=6)
            save(fig, "fig8_back_end_%s.png" % scen)

    suite = results.get("suite")
    if suite:
        ms = suite["missions"]
        fig, axes = plt.subplots(1, 3, figsize=(15, 4))
        axes[0].hist([r["min_separation_m"] for r in ms if r["min_separation_m"] is not None], bins=20)
        axes[0].axvline(0.5, color="r", linestyle=":", label="contact (2 radii)")
        axes[0].axvline(1.0, color="k", linestyle=":", label="d_uav")
        axes[0].set_xlabel("min separation per mission [m]")
        axes[0].legend()
        axes[1].hist([r["spl"] for r in ms if r["spl"] is not None], bins=20)
        axes[1].set_xlabel("SPL per mission")
        for key in ("mapping_ms_median", "frontend_ms_median", "backend_ms_median"):
            axes[2].hist([r[key] for r in ms if r[key] is not None], bins=20, histtype="step", label=key[:-10])
        axes[2].set_xlabel("median latency per stage per mission [ms]")
        axes[2].legend()
        save(fig, "suite_distributions.png")
        # One mission whole: top and side view, separation over time (the first circle, else the first one).
        pick = next((r for r in ms if r["scenario"].startswith("circle") and r["success"]), ms[0])
        folder = os.path.join(out, "suite", pick["scenario"])
        tracks = read_ground_truth(folder)
        if tracks:
            fig, axes = plt.subplots(1, 3, figsize=(16, 5))
            world = {}
            if os.path.exists(os.path.join(folder, "world.json")):
                with open(os.path.join(folder, "world.json")) as f:
                    world = json.load(f)
            for o in world.get("obstacles", []):
                if o["type"] == "cylinder":
                    axes[0].add_patch(Circle((o["center"][0], o["center"][1]), o["radius"], color="0.3"))
            for aid, tr in sorted(tracks.items()):
                tr = np.array(tr)
                axes[0].plot(tr[:, 1], tr[:, 2], linewidth=1)
                axes[1].plot(tr[:, 1], tr[:, 3], linewidth=1)
            ids = sorted(tracks)
            arr = [np.array(tracks[i]) for i in ids]
            n = min(len(a) for a in arr)
            step = max(1, n // 2000)
            ts, seps = [], []
            for k in range(0, n, step):
                pts = np.array([a[k, 1:4] for a in arr])
                d = np.linalg.norm(pts[:, None, :] - pts[None, :, :], axis=2)
                d[np.diag_indices(len(ids))] = np.inf
                ts.append(arr[0][k, 0])
                seps.append(d.min())
            axes[2].plot(ts, seps)
            axes[2].axhline(1.0, color="k", linestyle=":", label="d_uav")
            axes[2].axhline(0.5, color="r", linestyle=":", label="contact")
            axes[0].set_aspect("equal")
            axes[0].set_title("%s: top view" % pick["scenario"])
            axes[1].set_title("side view (x, z)")
            axes[2].set_title("min separation over time")
            axes[2].set_xlabel("t [s]")
            axes[2].legend()
            for ax in axes:
                ax.grid(True, linewidth=0.3)
            save(fig, "suite_mission_%s.png" % pick["scenario"])

    scale = results.get("scale")
    if scale:
        fig, axes = plt.subplots(1, 2, figsize=(12, 4))
        for clock in ("lockstep", "realtime"):
            rs = [r for r in scale["runs"] if r["clock"] == clock and r["wall_per_sim_s"] and r["success"]]
            if rs:
                axes[0].plot([r["vehicles"] for r in rs], [r["wall_per_sim_s"] for r in rs], marker="o",
                             label=clock)
        failed = ["%s %s" % (r["vehicles"] or r["scenario"], r["clock"]) for r in scale["runs"] if not r["success"]]
        axes[0].set_title("failed (not drawn): " + ", ".join(failed) if failed else "every run succeeded",
                          fontsize=9)
        axes[0].axhline(1.0, color="k", linestyle=":", label="real time")
        axes[0].set_xlabel("vehicles")
        axes[0].set_ylabel("wall s per sim s")
        axes[0].legend()
        rs = [r for r in scale["runs"] if r["clock"] == "lockstep" and r.get("agent_cpu_s_mean") and r["sim_time_s"]]
        axes[1].plot([r["vehicles"] for r in rs], [r["agent_cpu_s_mean"] / r["sim_time_s"] for r in rs],
                     marker="o", label="agent CPU s per sim s")
        axes[1].plot([r["vehicles"] for r in rs], [(r.get("world_cpu_s") or 0) / r["sim_time_s"] for r in rs],
                     marker="s", label="world CPU s per sim s")
        axes[1].set_xlabel("vehicles")
        axes[1].legend()
        for ax in axes:
            ax.grid(True, linewidth=0.3)
        save(fig, "scaling.png")
    return written


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "results"))
    ap.add_argument("--bin", default=os.path.join(os.environ.get("BUILD_DIR", os.path.join(ROOT, "build")), "bin"))
    ap.add_argument("--stages", default="front,back,suite,scale,plots")
    ap.add_argument("--seeds", type=int, default=100, help="forests of the front-end comparison")
    ap.add_argument("--wall-limit", type=int, default=1200, help="wall seconds before a mission counts as hung")
    ap.add_argument("--tiny", action="store_true", help="a minute-long run of every stage (the harness's test)")
    ap.add_argument("--scale", default="", help="scale stage: only these runs, N[:lockstep|realtime],... (the "
                                                "others keep their last results)")
    args = ap.parse_args()
    stages = args.stages.split(",")
    unknown = [s for s in stages if s not in ("front", "back", "suite", "scale", "plots")]
    if unknown:
        sys.exit("results: unknown stage(s) %s (front, back, suite, scale, plots)" % ", ".join(unknown))
    for exe in ("results_front_end", "results_back_end", "swarm-launch"):
        if not os.path.exists(os.path.join(args.bin, exe)):
            sys.exit("results: %s not found in %s (build first: scripts/swarm build)" % (exe, args.bin))
    os.makedirs(args.out, exist_ok=True)
    summary_file = os.path.join(args.out, "results.json")
    results = {}
    if os.path.exists(summary_file):  # stages not run this time keep their last results
        with open(summary_file) as f:
            results = json.load(f)
    if any(s in stages for s in ("front", "back", "suite", "scale")):  # plots alone measure nothing
        results["machine"] = machine()
        results["command"] = "scripts/swarm results" + ("" if len(sys.argv) == 1 else " " + " ".join(sys.argv[1:]))
    t_all = time.monotonic()
    for stage, fn in (("front", run_front), ("back", run_back), ("suite", run_suite), ("scale", run_scale)):
        if stage in stages:
            t0 = time.monotonic()
            results[stage] = fn(args, args.out, results.get(stage)) if stage == "scale" else fn(args, args.out)
            results.setdefault("stage_seconds", {})[stage] = round(time.monotonic() - t0, 1)
            log("==> %s took %.0f s" % (stage, time.monotonic() - t0))
            with open(summary_file, "w") as f:
                json.dump(results, f, indent=1)
    if "plots" in stages:
        results["plots"] = plots(results, args.out)
    with open(summary_file, "w") as f:
        json.dump(results, f, indent=1)
    text = tables(results)
    with open(os.path.join(args.out, "tables.md"), "w") as f:
        f.write(text)
    print("\n" + text)
    log("results in %s (took %.0f s)" % (args.out, time.monotonic() - t_all))


if __name__ == "__main__":
    main()
