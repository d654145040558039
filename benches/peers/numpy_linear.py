#!/usr/bin/env python3
"""NumPy peer of configs/bench_linear.toml: what an engineer would write instead of
gyromc. The same vertical-damping gyrocompass + dead-reckoning equations as gyromc's marine
kernel (src/models/gyrocompass.rs, src/earth.rs, src/models/dead_reckoning.rs) on the study's
straight leg with a perfect log, integrated with the same fixed-step RK4 at the same step,
vectorised across runs (each state component one array over all runs). Draws come from NumPy's
generator (not gyromc's streams): the peer is for throughput, not for identical numbers.

Usage: python3 benches/peers/numpy_linear.py [--runs 20000] [--hours 1] [--step 1]
Prints one JSON line: runs, steps_per_run, wall_s, run_steps_per_s.
Install: pip install numpy. (On these machines run it with OPENBLAS_CORETYPE and
OPENBLAS_L2_SIZE unset; `cargo bench` does that for the peer's process only.)
"""
import argparse
import json
import math
import time

import numpy as np

OMEGA = 7.292115e-5
R = 6_371_000.0
G = 9.80665
KN = 1852.0 / 3600.0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=20000)
    ap.add_argument("--hours", type=float, default=1.0)
    ap.add_argument("--step", type=float, default=1.0)
    ap.add_argument("--output-interval", type=float, default=60.0)
    a = ap.parse_args()
    n, h = a.runs, a.step
    steps = int(round(a.hours * 3600.0 / h))
    per_out = int(round(a.output_interval / h))
    rng = np.random.default_rng(11)
    deg = math.pi / 180.0
    H = 5.0
    K = 0.1493 * rng.uniform(0.98, 1.02, n)
    D = 0.002 * rng.uniform(0.9, 1.1, n)
    d_alpha = rng.normal(0.0, 0.01, n) * deg / 3600.0
    d_beta = rng.normal(0.0, 0.01, n) * deg / 3600.0
    course = 45.0 * deg
    v = 15.0 * KN
    spsi, cpsi = math.sin(course), math.cos(course)
    vn, ve = v * cpsi, v * spsi
    lat0, lon0 = 45.0 * deg, -20.0 * deg
    # State: alpha, beta, lat, lon, lat_dr, lon_dr, distance (one array over runs each).
    x = np.zeros((7, n))
    x[0] = rng.uniform(-5.0, 5.0, n) * deg
    x[1] = rng.uniform(-5.0, 5.0, n) * deg / 60.0
    x[2], x[3], x[4], x[5] = lat0, lon0, lat0, lon0

    def rhs(x):
        alpha, beta, lat, _, lat_dr = x[0], x[1], x[2], x[3], x[4]
        sl, cl = np.sin(lat), np.cos(lat)
        tan_lat = sl / cl
        transport_up = ve * tan_lat / R
        coriolis = 2.0 * OMEGA * sl + transport_up
        u_e = -vn / R
        u_n = OMEGA * cl + ve / R
        u_u = OMEGA * sl + transport_up
        f_n = coriolis * ve
        f_e = -coriolis * vn
        sa, ca = np.sin(alpha), np.cos(alpha)
        sb, cb = np.sin(beta), np.cos(beta)
        level = sb + (f_n * ca + f_e * sa) / G
        m_e = -K * level
        m_u = -D * level
        dx = np.empty_like(x)
        dx[0] = u_u - (sb / cb) * (u_e * sa + u_n * ca) + m_e / (H * cb) + d_alpha
        dx[1] = u_n * sa - u_e * ca + m_u / H + d_beta
        dx[2] = vn / R
        dx[3] = ve / (R * cl)
        # Indicated heading psi - alpha.
        s_ind = spsi * ca - cpsi * sa
        c_ind = cpsi * ca + spsi * sa
        dx[4] = v / R * c_ind
        dx[5] = v / R * s_ind / np.cos(lat_dr)
        dx[6] = math.hypot(vn, ve)
        return dx

    n_out = steps // per_out + 1
    out = np.empty((n_out, 3, n))

    def record(k, x):
        out[k, 0] = np.degrees(-x[0])
        out[k, 1] = (x[4] - x[2]) * R / 1852.0
        out[k, 2] = (x[5] - x[3]) * R / 1852.0 * np.cos(x[2])

    t0 = time.perf_counter()
    record(0, x)
    for i in range(steps):
        k1 = rhs(x)
        k2 = rhs(x + 0.5 * h * k1)
        k3 = rhs(x + 0.5 * h * k2)
        k4 = rhs(x + h * k3)
        x = x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        if (i + 1) % per_out == 0:
            record((i + 1) // per_out, x)
    wall = time.perf_counter() - t0
    print(json.dumps({
        "runs": n,
        "steps_per_run": steps,
        "wall_s": wall,
        "run_steps_per_s": n * steps / wall,
        "final_heading_error_deg_rms": float(np.sqrt(np.mean(out[-1, 0] ** 2))),
    }))


if __name__ == "__main__":
    main()
