#!/usr/bin/python3
"""Overhead of the lyapac Python module (issue 30): one Model.fk call from Python, and
lyapac.simulate of a 20 s run against `lyapac simulate` for the same run. A timing script, not
a test: it prints numbers (and writes them as JSON with --out), it asserts nothing.

Usage (from the source tree, Debian's interpreter):
  PYTHONPATH=build/release/python /usr/bin/python3 bench/python_overhead.py \
      --cli build/release/cli/lyapac [--repeats 5] [--out bench-python.json]
"""
import argparse
import json
import os
import subprocess
import tempfile
import time
import timeit

import numpy as np

import lyapac


def fk_call_us(repeats, number=200000):
    m = lyapac.model("ur10")
    q = np.array([0.1, -1.2, 1.3, -1.6, -1.57, 0.3])
    T = m.fk(q)
    assert T.shape == (4, 4)  # correctness after the loop is the C++ benchmarks' rule; here before
    times = timeit.repeat(lambda: m.fk(q), number=number, repeat=repeats)
    noop = timeit.repeat(lambda: None, number=number, repeat=repeats)
    return 1e6 * min(times) / number, 1e6 * min(noop) / number


def simulate_times(cli, scenario, controller, duration_s, repeats):
    s = lyapac.load_scenario(scenario)
    py_times, cli_times = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(repeats):
            start = time.perf_counter()
            run = lyapac.simulate(s, controller=controller, duration_s=duration_s)
            py_times.append(time.perf_counter() - start)
            out = os.path.join(tmp, "sim%d" % i)
            start = time.perf_counter()
            subprocess.run([cli, "simulate", scenario, "--out", out, "--controller", controller,
                            "--duration-s", repr(duration_s)], check=True,
                           stdout=subprocess.DEVNULL)
            cli_times.append(time.perf_counter() - start)
            with open(os.path.join(out, "summary.json")) as f:
                ref = json.load(f)
            same = ref["accumulated_cost"] == run["summary"]["accumulated_cost"]
    return min(py_times), min(cli_times), run["q"].shape, same


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cli", required=True, help="the lyapac CLI of the same build")
    ap.add_argument("--scenario", default="scenarios/paper-sim.yaml")
    ap.add_argument("--controller", default="ac")
    ap.add_argument("--duration-s", type=float, default=20.0)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--out", help="write the numbers as JSON")
    a = ap.parse_args()
    fk_us, noop_us = fk_call_us(a.repeats)
    py_s, cli_s, shape, same = simulate_times(a.cli, a.scenario, a.controller, a.duration_s,
                                              a.repeats)
    result = {
        "fk_call_us": fk_us, "python_noop_call_us": noop_us,
        "simulate_python_s": py_s, "simulate_cli_s": cli_s, "simulate_ratio": py_s / cli_s,
        "simulate_steps": shape[0], "simulate_same_cost_as_cli": same,
        "controller": a.controller, "duration_s": a.duration_s, "repeats": a.repeats,
        "load_1min": os.getloadavg()[0], "cpus": os.cpu_count(),
    }
    print("fk from Python: %.3f us per call (a no-op lambda: %.3f us)" % (fk_us, noop_us))
    print("simulate %s %.0f s: Python %.3f s (arrays of %d steps), CLI %.3f s (writes steps.csv): "
          "ratio %.2f; same accumulated cost: %s" % (a.controller, a.duration_s, py_s, shape[0],
                                                      cli_s, py_s / cli_s, same))
    print("(best of %d; load average %.1f on %d CPUs)" % (a.repeats, result["load_1min"],
                                                          result["cpus"]))
    if a.out:
        with open(a.out, "w") as f:
            json.dump(result, f, indent=2)


if __name__ == "__main__":
    main()
