#!/usr/bin/env python3
"""Independent reference for the thesis' Table 3 forward-kinematics run.

Table 3 (thesis 3.2.4) drives the carriages and the cable lengths with functions of time that
are not consistent with any pose, so forward kinematics is a least-squares problem. This script
solves it with scipy's `least_squares` (trust-region reflective with a finite-difference
Jacobian, and a different parameterisation from the Rust solver: position + REP-103
roll/pitch/yaw) every 0.1 s from 0 to 20 s, each solve warm-started from the previous solution,
and writes tests/fixtures/fk_table3.json. Each sample stores the start it was solved from, so the
Rust test can start its own solver from the same point: the lengths are far from consistent
(residual ~1 m) and the platform pitches through large angles, so the least-squares problem has
several minima and only a common start makes the comparison meaningful.

Run from the repository root:  python3 tests/scripts/make_fk_table3_fixture.py
Needs: numpy, scipy (tests/scripts/requirements.txt).
"""
import json
import math
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

from thesis_robot import cable_spans, rotation_matrix


def table3(t):
    """Carriage heights c_i(t) and cable lengths rho_i(t) of Table 3 (m)."""
    s = 0.5 * math.sin(t)
    base = math.sqrt(3 * 3.25 ** 2)
    heights = [7.5 + s, 0.5 + s, 7.5 + s, 0.5 + s, 7.5 - s, 0.5 - s, 7.5 - s, 0.5 - s]
    lengths = [base - s] * 4 + [base + s] * 4
    return np.array(heights), np.array(lengths)


def residuals(x, heights, lengths):
    spans, _ = cable_spans(x[:3], x[3:], heights)
    return np.linalg.norm(spans, axis=1) - lengths


def main():
    x = np.array([3.5, 3.5, 4.0, 0.0, 0.0, 0.0])
    samples = []
    for k in range(201):
        t = round(0.1 * k, 10)
        heights, lengths = table3(t)
        start = x.copy()
        result = least_squares(
            residuals, x, args=(heights, lengths), method="trf",
            xtol=1e-15, ftol=1e-15, gtol=1e-15, max_nfev=10000,
        )
        x = result.x
        samples.append({
            "t": t,
            "heights": heights.tolist(),
            "start_position": start[:3].tolist(),
            "start_rpy": start[3:].tolist(),
            "lengths": lengths.tolist(),
            "position": x[:3].tolist(),
            "rpy": x[3:].tolist(),
            "rotation_matrix": rotation_matrix(x[3:]).tolist(),
            "residual_norm": float(np.linalg.norm(result.fun)),
        })
    out = {
        "source": "tests/scripts/make_fk_table3_fixture.py (scipy.optimize.least_squares, trf)",
        "samples": samples,
    }
    path = Path(__file__).resolve().parents[1] / "fixtures" / "fk_table3.json"
    path.write_text(json.dumps(out, indent=1) + "\n")
    print(f"wrote {path}: {len(samples)} samples")


if __name__ == "__main__":
    main()
