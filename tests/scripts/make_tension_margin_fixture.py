#!/usr/bin/env python3
"""Independent reference for the tension margin: 2000 random poses of the thesis robot, each with
random carriage heights, solved as an LP by scipy's HiGHS.

Margin = max s subject to W t + w = 0 and t_min + s <= t <= t_max - s (N); feasible iff >= 0.
W is built with the inverse kinematics of thesis_robot.py (REP-103 roll, pitch, yaw via scipy's
Rotation), independently of the Rust code. Writes
tests/fixtures/tension_margin_highs.json.

Run from the repository root:  python3 tests/scripts/make_tension_margin_fixture.py
Needs: numpy, scipy (tests/scripts/requirements.txt).
"""
import json
from pathlib import Path

import numpy as np
from scipy.optimize import linprog

from thesis_robot import cable_spans

WEIGHT_N = 25.0
T_MIN, T_MAX = 20.0, 120.0
Z_LIMITS, MIN_GAP = (0.0, 10.0), 0.1
BOX_MIN, BOX_MAX = np.array([0.0, 0.0, 0.0]), np.array([7.0, 7.0, 7.5])
SAMPLES = 2000


def random_heights(rng):
    """Carriage heights keeping the crossed layout: on each rail the odd cable (index 0, 2, 4,
    6) anywhere in the upper half of the limits, the even one in the lower half, at least
    MIN_GAP apart (resampled otherwise)."""
    low, high = Z_LIMITS
    mid = 0.5 * (low + high)
    z = np.zeros(8)
    for rail in range(4):
        while True:
            upper, lower = rng.uniform(mid, high), rng.uniform(low, mid)
            if upper - lower >= MIN_GAP:
                break
        z[2 * rail], z[2 * rail + 1] = upper, lower
    return z


def structure_matrix(position, rpy, heights):
    spans, offsets = cable_spans(position, rpy, heights)
    u = spans / np.linalg.norm(spans, axis=1, keepdims=True)
    return np.vstack([u.T, np.cross(offsets, u).T])


def margin(w_matrix):
    n = w_matrix.shape[1]
    wrench = np.array([0, 0, -WEIGHT_N, 0, 0, 0.0])
    # Variables (t_1..t_n, s); maximise s.
    c = np.zeros(n + 1)
    c[-1] = -1.0
    a_eq = np.hstack([w_matrix, np.zeros((6, 1))])
    b_eq = -wrench
    eye = np.eye(n)
    ones = np.ones((n, 1))
    a_ub = np.vstack([np.hstack([eye, ones]), np.hstack([-eye, ones])])
    b_ub = np.concatenate([np.full(n, T_MAX), np.full(n, -T_MIN)])
    result = linprog(
        c, A_ub=a_ub, b_ub=b_ub, A_eq=a_eq, b_eq=b_eq, bounds=[(None, None)] * (n + 1),
        method="highs",
        options={"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10},
    )
    if result.status != 0:
        raise RuntimeError(f"HiGHS: {result.message}")
    return float(result.x[-1])


def main():
    rng = np.random.default_rng(20261213)
    samples = []
    for _ in range(SAMPLES):
        position = rng.uniform(BOX_MIN, BOX_MAX)
        rpy = rng.uniform(-0.2, 0.2, size=3)
        heights = random_heights(rng)
        samples.append({
            "position": position.tolist(),
            "rpy": rpy.tolist(),
            "heights": heights.tolist(),
            "margin_n": margin(structure_matrix(position, rpy, heights)),
        })
    infeasible = sum(s["margin_n"] < 0 for s in samples)
    out = {
        "source": "tests/scripts/make_tension_margin_fixture.py (scipy.optimize.linprog, HiGHS)",
        "robot": "params/robots/thesis_8cable.yaml",
        "samples": samples,
    }
    path = Path(__file__).resolve().parents[1] / "fixtures" / "tension_margin_highs.json"
    path.write_text(json.dumps(out) + "\n")
    print(f"wrote {path}: {len(samples)} samples, {infeasible} infeasible")


if __name__ == "__main__":
    main()
