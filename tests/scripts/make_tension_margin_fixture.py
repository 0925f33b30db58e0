"""Independent reference for the tension margin: a 2000-pose subsample (every 50th) of the
100 000 configurations of the Rust property test, solved as an LP by scipy's HiGHS.

Margin = max s subject to W t + w = 0 and t_min + s <= t <= t_max - s (N); feasible iff >= 0.
The configurations come from the same SplitMix64 stream as
nodes/cdpm_core/tests/tension_allocation.rs (bit-identical: the Rust test checks the stored
poses), and W from the inverse kinematics of thesis_robot.py, independently of the Rust code.
Writes tests/fixtures/tension_margin_highs.json.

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
BOX_MIN, BOX_MAX = (0.0, 0.0, 0.0), (7.0, 7.0, 7.5)
POSES, CHUNK, EVERY = 100_000, 1_000, 50
MASK = (1 << 64) - 1


class SplitMix64:
    """The generator of the Rust property test, step for step."""

    def __init__(self, seed):
        self.state = seed & MASK

    def next_u64(self):
        self.state = (self.state + 0x9E3779B97F4A7C15) & MASK
        z = self.state
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK
        return z ^ (z >> 31)

    def uniform(self, lo, hi):
        return lo + (hi - lo) * ((self.next_u64() >> 11) * 2.0 ** -53)


def configuration(rng):
    """Position uniform in the thesis box, roll/pitch/yaw in +-0.2 rad, and per rail the upper
    carriage (cable index 0, 2, 4, 6) in the upper half of its limits, the lower one in the
    lower half, resampled until at least MIN_GAP apart."""
    position = [rng.uniform(lo, hi) for lo, hi in zip(BOX_MIN, BOX_MAX)]
    rpy = [rng.uniform(-0.2, 0.2) for _ in range(3)]
    low, high = Z_LIMITS
    mid = 0.5 * (low + high)
    heights = [0.0] * 8
    for rail in range(4):
        while True:
            upper, lower = rng.uniform(mid, high), rng.uniform(low, mid)
            if upper - lower >= MIN_GAP:
                break
        heights[2 * rail], heights[2 * rail + 1] = upper, lower
    return position, rpy, heights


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
    samples = []
    for chunk in range(POSES // CHUNK):
        rng = SplitMix64(chunk)
        for k in range(CHUNK):
            position, rpy, heights = configuration(rng)
            index = chunk * CHUNK + k
            if index % EVERY:
                continue
            w_matrix = structure_matrix(np.array(position), np.array(rpy), np.array(heights))
            samples.append({
                "index": index,
                "position": position,
                "rpy": rpy,
                "heights": heights,
                "margin_n": margin(w_matrix),
            })
    infeasible = sum(s["margin_n"] < 0 for s in samples)
    out = {
        "source": "tests/scripts/make_tension_margin_fixture.py (scipy.optimize.linprog, HiGHS)",
        "robot": "params/robots/thesis_8cable.yaml",
        "every": EVERY,
        "samples": samples,
    }
    path = Path(__file__).resolve().parents[1] / "fixtures" / "tension_margin_highs.json"
    path.write_text(json.dumps(out) + "\n")
    print(f"wrote {path}: {len(samples)} samples, {infeasible} infeasible")


if __name__ == "__main__":
    main()
