#!/usr/bin/env python3
"""Writes the tracking-IK targets and seeds of docs/performance.md ("`robocal ik --targets
--seeds` against the library").

    python3 crates/ik/benches/gen_tracking_targets.py --robocal target/bench/robocal --out DIR

For each of N targets (default 2000), in this order from Python's `random` seeded with
20260101: six joint angles uniform in [-120, 120] deg (the answer), then six seed offsets
drawn from N(0, 0.05 rad), one per joint. The target pose is the answer's TCP pose from
`robocal fk --robot ROBOT --joints ... --json` (no tool: the flange).

Written into DIR (created if missing):
- `targets.csv`: `x_mm,y_mm,z_mm,u_deg,v_deg,w_deg`, the TCP pose in the robot's world frame
  (the base frame of a built-in robot), thesis RPY `R = Rz(w) Ry(v) Rx(u)`;
- `seeds.csv`: `q1_deg..q6_deg`, the answer plus the offsets, one row per target;
- `answers.csv`: `q1_deg..q6_deg`, the joints each target was made from.
The CSVs carry a header row, which `robocal ik` skips.
"""

import argparse
import json
import math
import os
import random
import subprocess
import sys

SEED = 20260101
JOINT_RANGE_DEG = 120.0
SIGMA_RAD = 0.05
N_JOINTS = 6


def fk_pose(robocal, robot, joints_deg):
    """TCP position (mm) and thesis RPY (deg) of `joints_deg` from `robocal fk --json`."""
    joints = ",".join(repr(v) for v in joints_deg)
    out = subprocess.run(
        [robocal, "fk", "--robot", robot, "--joints", joints, "--json"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    doc = json.loads(out)
    return [v * 1e3 for v in doc["position_m"]] + list(doc["rpy_deg"])


def row(values):
    return ",".join(repr(v) for v in values) + "\n"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robocal", required=True, help="path of the robocal binary")
    parser.add_argument("--out", required=True, help="output directory")
    parser.add_argument("--robot", default="indy7")
    parser.add_argument("--n", type=int, default=2000)
    args = parser.parse_args()
    if args.n < 1:
        sys.exit("--n must be at least 1")
    os.makedirs(args.out, exist_ok=True)
    rng = random.Random(SEED)
    joint_header = ",".join(f"q{i + 1}_deg" for i in range(N_JOINTS)) + "\n"
    targets = ["x_mm,y_mm,z_mm,u_deg,v_deg,w_deg\n"]
    seeds = [joint_header]
    answers = [joint_header]
    for _ in range(args.n):
        answer = [rng.uniform(-JOINT_RANGE_DEG, JOINT_RANGE_DEG) for _ in range(N_JOINTS)]
        seed = [a + math.degrees(rng.gauss(0.0, SIGMA_RAD)) for a in answer]
        targets.append(row(fk_pose(args.robocal, args.robot, answer)))
        seeds.append(row(seed))
        answers.append(row(answer))
    for name, lines in (("targets.csv", targets), ("seeds.csv", seeds), ("answers.csv", answers)):
        with open(os.path.join(args.out, name), "w", encoding="utf-8") as f:
            f.writelines(lines)
    print(f"{args.n} targets in {args.out}")


if __name__ == "__main__":
    main()
