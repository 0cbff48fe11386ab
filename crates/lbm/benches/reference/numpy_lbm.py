#!/usr/bin/env python3
"""A vectorised NumPy D2Q9 BGK solver (the study's approach: whole-array equilibrium, streaming
by np.roll), timed in MLUPS per CPU second, as the reference point of the lbm crate's kernel.

Usage: python3 numpy_lbm.py [N ...]   (default 1024; f32 and f64, Taylor-Green start,
tau = 0.8, no force; NumPy's element-wise kernels run on one thread)
Not part of the test suite.
"""
import sys
import time

import numpy as np

# Python scalars, so that f32 arrays stay f32 (NumPy 2 promotes by array dtype only).
CX = [0, 1, 0, -1, 0, 1, -1, -1, 1]
CY = [0, 0, 1, 0, -1, 1, 1, -1, -1]
W = [4 / 9] + [1 / 9] * 4 + [1 / 36] * 4


def equilibrium(rho, ux, uy, dtype):
    base = 1 - 1.5 * (ux * ux + uy * uy)
    feq = np.empty((9,) + rho.shape, dtype=dtype)
    for i in range(9):
        cu = CX[i] * ux + CY[i] * uy
        feq[i] = W[i] * rho * (base + cu * (3 + 4.5 * cu))
    return feq


def step(f, omega, dtype):
    rho = f.sum(axis=0)
    ux = (f[1] - f[3] + f[5] - f[6] - f[7] + f[8]) / rho
    uy = (f[2] - f[4] + f[5] + f[6] - f[7] - f[8]) / rho
    f += omega * (equilibrium(rho, ux, uy, dtype) - f)
    for i in range(1, 9):
        f[i] = np.roll(f[i], (CY[i], CX[i]), axis=(0, 1))
    assert f.dtype == dtype
    return f


def mlups(n, dtype, min_cpu=2.0):
    k = 2 * np.pi / n
    x, y = np.meshgrid(np.arange(n), np.arange(n))
    u0 = 0.02
    ux = (-u0 * np.cos(k * x) * np.sin(k * y)).astype(dtype)
    uy = (u0 * np.sin(k * x) * np.cos(k * y)).astype(dtype)
    rho = (1 - 0.75 * u0 * u0 * (np.cos(2 * k * x) + np.cos(2 * k * y))).astype(dtype)
    f = equilibrium(rho, ux, uy, dtype)
    omega = 1 / 0.8
    step(f, omega, dtype)
    steps, t0 = 0, time.process_time()
    while time.process_time() - t0 < min_cpu:
        f = step(f, omega, dtype)
        steps += 1
    return steps * n * n / (time.process_time() - t0) * 1e-6


for arg in sys.argv[1:] or ["1024"]:
    n = int(arg)
    for dtype in (np.float32, np.float64):
        print(f"numpy D2Q9 BGK {np.dtype(dtype).name} {n}²: {mlups(n, dtype):.1f} MLUPS per CPU second")
