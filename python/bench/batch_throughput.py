"""Benchmark: decision cycles a second of `vfrcas.Batch` from Python.

    python3 python/bench/batch_throughput.py [--n 4096] [--seconds 90] [--threads 1 2]

`n` independent encounters (an ownship at 25-80 m/s and an intruder on a collision course from
a random direction, meeting in 40-80 s, missing by 0-400 m), flown in closed loop at the DMS's
5 Hz: each ownship turns at its `commanded_heading_rate_rad_s` (a kinematic rate follower,
numpy), the intruders fly straight. A cycle is one element's decision cycle; the time counts
everything Python does per step (the arrays in and out, the follower) as well as the DMSs.
"""

import argparse
import math
import time

import numpy as np

import vfrcas

DT_S = 0.2


def encounter_set(n, seed):
    rng = np.random.default_rng(seed)
    v_own = rng.uniform(25, 80, n)
    t_c = rng.uniform(40, 80, n)
    h = rng.uniform(0, 2 * math.pi, n)
    v = rng.uniform(15, 100, n)
    miss = rng.uniform(0, 400, n)
    iv = np.stack([v * np.cos(h), v * np.sin(h), np.zeros(n)], axis=1)
    meet = np.stack([v_own * t_c, miss, np.full(n, 1000.0)], axis=1)
    ip = meet - iv * t_c[:, None]
    return v_own, ip, iv


def fly(n, seconds, threads, seed=2026):
    v_own, ip, iv = encounter_set(n, seed)
    batch = vfrcas.Batch(n, slots=1)
    pos = np.zeros((n, 3))
    pos[:, 2] = 1000.0
    psi = np.zeros(n)
    steps = int(seconds / DT_S)
    advised = 0
    t0 = time.perf_counter()
    for k in range(steps):
        t = k * DT_S
        vel = np.stack([v_own * np.cos(psi), v_own * np.sin(psi), np.zeros(n)], axis=1)
        out = batch.step(t, pos, vel, (ip + iv * t)[:, None, :], iv[:, None, :], threads=threads)
        rate = np.nan_to_num(out.commanded_heading_rate_rad_s)
        advised += int((out.ra != 0).sum())
        psi = psi + rate * DT_S
        pos = pos + vel * DT_S
    elapsed = time.perf_counter() - t0
    return n * steps / elapsed, elapsed, advised / (n * steps)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n", type=int, default=4096)
    p.add_argument("--seconds", type=float, default=90.0)
    p.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    a = p.parse_args()
    for th in a.threads:
        rate, el, share = fly(a.n, a.seconds, th)
        print(f"threads {th}: {a.n} encounters x {int(a.seconds / DT_S)} cycles in {el:.2f} s: "
              f"{rate:,.0f} decision cycles/s ({share:.0%} of cycles with an advisory)")


if __name__ == "__main__":
    main()
