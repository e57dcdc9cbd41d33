#!/usr/bin/env python3
"""Headless ticks per second of pfc's simulator and of ir-sim (PyPI ir-sim) side by side; print the ratio.

    python bench/irsim.py                                   # pfc, and ir-sim if this interpreter has it
    python bench/irsim.py --irsim-python /tmp/irv/bin/python
    python bench/irsim.py --json                            # one JSON object, for run_all

What is compared: one robot in the paper_corridor world (2 x 9 m, three boxes) stepped for 3000
ticks of 0.2 s with nothing drawn. pfc (specs/quadruped.pf on specs/worlds/paper_corridor.yaml,
best of 3 runs per seed, several seeds): every tick casts 8 distance rays, reads the compass and
the landmark receivers with noise, runs the compiled PF controller and checks the footprint for
collisions. ir-sim (bench/irsim_world.yaml, best of 3 runs): every `env.step()` runs the robot's
built-in `dash` behaviour (straight at the goal), integrates differential-drive kinematics,
rebuilds its shapely STRtree, casts the `lidar2d` beams (8, to match pfc, and again with
ir-sim's default count) and checks collisions and arrival for every object.

What is not equal: pfc's robot is driven by the compiled PF controller (arbitration, modes,
noisy sensors, gait slip), ir-sim's by a two-line go-to-goal rule with no noise; pfc's geometry
is Python on a segment grid, compiled by Cython at install (interpreted where it could not be
built: the figure says which), ir-sim's is shapely (GEOS) and numpy, so its cost per step is
mostly fixed overhead, not per ray; ir-sim also records the trajectory every step. pfc's
rays point at -90..90 deg and 180 deg, ir-sim's 8 beams 45 deg apart all round. ir-sim's
robot is a 15 cm circle at pfc's mean speed (~1 cm/s), so it neither arrives nor collides
within 3000 ticks; were it to stop early the environment is reset and stepping goes on, and
only the steps executed are counted. The ir-sim part runs in a subprocess of `--irsim-python`
(default: $PFC_IRSIM_PYTHON, else this interpreter), since ir-sim is no dependency of pfc.
"""

import argparse
import json
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.join(HERE, "..")
sys.path.insert(0, ROOT)

TICKS = 3000          # 600 s of 0.2 s ticks, as bench/sim.py runs pfc
RUNS = 3              # best of
WORLD = os.path.join(HERE, "irsim_world.yaml")
HOW_TO_GET = ("python -m venv /tmp/irv && /tmp/irv/bin/pip install ir-sim==2.12.0, "
              "then: python bench/irsim.py --irsim-python /tmp/irv/bin/python")


def pfc_figures(seeds: int) -> dict:
    """Ticks per second of pfc's simulator, measured as bench/sim.py measures it."""
    from sim import ticks_per_second

    rate, ticks = ticks_per_second(seeds, RUNS, TICKS * 0.2)
    return {"pfc_ticks_per_s": rate, "pfc_us_per_tick": 1e6 / rate, "pfc_ticks": ticks, "pfc_seeds": seeds}


# ---------------------------------------------------------------- ir-sim, in its own interpreter
def irsim_child(ticks: int, runs: int) -> None:
    """Run inside the ir-sim interpreter: print one JSON line with the figures (or the error)."""
    # this file is bench/irsim.py: with bench/ on sys.path `import irsim` would import itself
    sys.path[:] = [p for p in sys.path if os.path.abspath(p or os.curdir) != HERE]
    out = sys.stdout
    sys.stdout = sys.stderr     # ir-sim prints matplotlib backend attempts and logs to stdout
    try:
        import irsim
    except ImportError as e:
        print(json.dumps({"error": f"cannot import irsim with {sys.executable}: {e}"}), file=out)
        return
    import inspect
    import tempfile

    import yaml
    from irsim.world.sensors.lidar2d import Lidar2D

    with open(WORLD) as f:
        config = yaml.safe_load(f)
    default_beams = inspect.signature(Lidar2D.__init__).parameters["number"].default
    figures = {"irsim_version": irsim.__version__, "irsim_default_beams": default_beams}
    sensor = config["robot"][0]["sensors"][0]
    runs_for = [("irsim", sensor["number"])]
    if default_beams != sensor["number"]:
        runs_for.append(("irsim_default_beams", default_beams))
    for key, beams in runs_for:
        sensor["number"] = beams
        with tempfile.NamedTemporaryFile("w", suffix=".yaml", delete=False) as f:
            yaml.safe_dump(config, f)
        try:
            best = None
            resets = 0
            for _ in range(runs):
                # headless: no figure, window or keyboard; render() (the only plt.pause) is never called
                env = irsim.make(f.name, headless=True, display=False, log_level="CRITICAL")
                robot = env.robot
                assert robot.lidar is not None and robot.lidar.number == beams
                start = time.perf_counter()
                for _ in range(ticks):
                    env.step()
                    if robot.stop_flag or robot.arrive:     # collided or arrived: start over
                        env.reset()
                        resets += 1
                elapsed = time.perf_counter() - start
                final_y = float(robot.state[1, 0])
                env.end(0)
                best = elapsed if best is None or elapsed < best else best
        finally:
            os.unlink(f.name)
        figures.update({f"{key}_ticks_per_s": ticks / best, f"{key}_us_per_tick": 1e6 * best / ticks,
                        f"{key}_steps_per_run": ticks, f"{key}_resets": resets, f"{key}_final_y_m": final_y})
    figures["irsim_beams"] = runs_for[0][1]
    print(json.dumps(figures), file=out)


def irsim_figures(python: str, ticks: int, runs: int) -> dict:
    """The child's JSON, or {"error": ...} when it cannot run or ir-sim is missing."""
    try:
        proc = subprocess.run([python, os.path.abspath(__file__), "--child", "--ticks", str(ticks),
                               "--runs", str(runs)], cwd=ROOT, capture_output=True, text=True, timeout=300)
    except (OSError, subprocess.TimeoutExpired) as e:
        return {"error": f"cannot run {python}: {e}"}
    for line in reversed(proc.stdout.splitlines()):
        if line.startswith("{"):
            return json.loads(line)
    tail = proc.stderr.strip().splitlines()[-5:]
    return {"error": f"{python} exited {proc.returncode} without figures: " + " | ".join(tail)}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--irsim-python", default=os.environ.get("PFC_IRSIM_PYTHON") or sys.executable,
                    help="interpreter with ir-sim installed (default: $PFC_IRSIM_PYTHON, else this one)")
    ap.add_argument("--seeds", type=int, default=3, help="pfc seeds, best of 3 runs each (default 3)")
    ap.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--ticks", type=int, default=TICKS, help=argparse.SUPPRESS)
    ap.add_argument("--runs", type=int, default=RUNS, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        irsim_child(args.ticks, args.runs)
        return

    result = pfc_figures(args.seeds)
    ir = irsim_figures(args.irsim_python, TICKS, RUNS)
    result["irsim_python"] = args.irsim_python
    for key in ("irsim_ticks_per_s", "irsim_beams", "irsim_version", "ratio",
                "irsim_default_beams_ticks_per_s", "ratio_default_beams"):
        result[key] = None
    if "error" in ir:
        result["irsim_error"] = ir["error"]
    else:
        result.update(ir)
        result["ratio"] = result["pfc_ticks_per_s"] / ir["irsim_ticks_per_s"]
        if ir.get("irsim_default_beams_ticks_per_s"):
            result["ratio_default_beams"] = result["pfc_ticks_per_s"] / ir["irsim_default_beams_ticks_per_s"]
    if args.json:
        print(json.dumps(result))
        return

    import pfc.sim
    build = "compiled kernel" if pfc.sim.COMPILED else "interpreted: not compiled at install"
    print(f"paper_corridor, headless, {TICKS} ticks of 0.2 s per run, one core; pfc's simulator {build}")
    print(f"{'simulator':<34}{'ticks/s':>10}{'us/tick':>10}")
    print(f"{'pfc (8 rays, ' + str(args.seeds) + ' seeds, best of 3)':<34}"
          f"{result['pfc_ticks_per_s']:>10.0f}{result['pfc_us_per_tick']:>10.1f}")
    if "error" in ir:
        print(f"ir-sim: not measured: {ir['error']}")
        print(f"to get it: {HOW_TO_GET}")
        return
    name = f"ir-sim {ir['irsim_version']} ({ir['irsim_beams']} beams, best of 3)"
    print(f"{name:<34}{ir['irsim_ticks_per_s']:>10.0f}{ir['irsim_us_per_tick']:>10.1f}")
    if ir.get("irsim_default_beams_ticks_per_s"):
        name = f"ir-sim ({ir['irsim_default_beams']} beams = its default)"
        print(f"{name:<34}{ir['irsim_default_beams_ticks_per_s']:>10.0f}"
              f"{ir['irsim_default_beams_us_per_tick']:>10.1f}")
    resets = ir["irsim_resets"] + ir.get("irsim_default_beams_resets", 0)
    print(f"ratio pfc / ir-sim: {result['ratio']:.1f}x ({ir['irsim_beams']} beams)"
          + (f", {result['ratio_default_beams']:.1f}x ({ir['irsim_default_beams']} beams)"
             if result["ratio_default_beams"] else "")
          + (f"; ir-sim robot stopped and was reset {resets} time(s)" if resets else ""))


if __name__ == "__main__":
    main()
