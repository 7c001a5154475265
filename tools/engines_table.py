#!/usr/bin/env python3
"""The two-engine table of docs/guide/two-engines.md: each shipped system run on the rapier rig
and on the MuJoCo rig, side by side, from the runs' report.json.

    bash .ci/mujoco && cargo build --release --features mujoco
    python3 tools/engines_table.py [--seed N] [--mmt target/release/mmt]

Prints Markdown. Columns: right submodel over zone time; the largest
per-axis NRMSE over the contact zones (x/y/z, %); the largest |μ error| and
|mass error| over the contact zones; the longest parameter C_t over the
contact zones; the largest one-tick device-force step; the run's speed
(simulated over wall time, log, report and figures included).
"""
import argparse
import json
import re
import subprocess
import sys
import tempfile
from pathlib import Path

PAIRS = [
    ("thesis reactive, thesis lab", "thesis/reactive.ron", "mujoco/thesis-reactive.ron"),
    ("thesis proactive, thesis lab", "thesis/proactive.ron", "mujoco/thesis-proactive.ron"),
    ("improved proactive, thesis lab", "improved/proactive.ron", "mujoco/proactive.ron"),
    ("multiple-model, thesis lab", "improved/multiple-model.ron", "mujoco/multiple-model.ron"),
    ("multiple-model with map, thesis lab", "improved/multiple-model-map.ron", "mujoco/multiple-model-map.ron"),
    ("learned map, thesis lab", "improved/proactive-learned-map.ron", "mujoco/proactive-learned-map.ron"),
    ("improved proactive, wall", "worlds/wall-improved.ron", "mujoco/wall-improved.ron"),
    ("improved proactive, slope", "worlds/slope-improved.ron", "mujoco/slope-improved.ron"),
    ("improved proactive, boxes", "worlds/boxes-improved.ron", "mujoco/boxes-improved.ron"),
]


def run(mmt, env, seed, out):
    p = subprocess.run([mmt, "run", str(env), "--seed", str(seed), "--out", str(out)],
                       capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"{env}: mmt run failed:\n{p.stderr}")
    speed = re.search(r"\((\d+)x real time\)", p.stdout + p.stderr)
    return json.loads((out / "report.json").read_text()), speed.group(1) if speed else "-"


def fmt(v, scale=1.0, digits=1):
    return "-" if v is None else f"{v * scale:.{digits}f}"


def row(report, speed):
    contact = [z for z in report["zones"] if z["zone"] != "Free"]
    nrmse = [max((z["nrmse"][a] for z in contact if z["nrmse"][a] is not None), default=None)
             for a in range(3)]
    mu = max((abs(z["friction_error"]) for z in contact if z["friction_error"] is not None), default=None)
    mass = max((abs(z["mass_error"]) for z in contact if z["mass_error"] is not None), default=None)
    ct = [z["parameter_convergence"] for z in contact]
    ct = None if not ct or any(c is None for c in ct) else max(ct)
    step = max((z["max_device_step"] for z in report["zones"]), default=None)
    return [fmt(report["correct_fraction"], 100), "/".join(fmt(n, 100) for n in nrmse),
            fmt(mu, 1, 3), fmt(mass, 1, 3), "never" if ct is None and contact else fmt(ct, 1, 2),
            fmt(step, 1, 3), f"{speed}x"]


def main():
    a = argparse.ArgumentParser()
    a.add_argument("--seed", type=int, default=1)
    a.add_argument("--mmt", default="target/release/mmt")
    o = a.parse_args()
    root = Path(__file__).resolve().parent.parent / "environments"
    print("| system, world | engine | right (%) | contact NRMSE x/y/z (%) | max μ error | max mass error (kg) "
          "| parameter C_t (s) | largest step (N) | speed |")
    print("|---|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for i, (label, rapier, mujoco) in enumerate(PAIRS):
            for engine, env in (("rapier", rapier), ("MuJoCo", mujoco)):
                report, speed = run(o.mmt, root / env, o.seed, Path(tmp) / f"{i}-{engine}")
                print(f"| {label if engine == 'rapier' else ''} | {engine} | " + " | ".join(row(report, speed)) + " |")


if __name__ == "__main__":
    main()
