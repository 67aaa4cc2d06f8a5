#!/usr/bin/python3
"""An independent, deliberately plain implementation of the published 10 ms stepper
(docs/model.md §N3, from the design notes' §3), written densely with numpy straight from that
specification -- no shared code with the C++ stepper. It generates the golden trace that tests/unit/integrate_published_test.cpp
compares the C++ stepper against (to 1e-12 relative).

usage: published_oracle.py OUTDIR   (writes trajectory.csv, weights.csv and golden_*.csv)
"""
import math
import os
import sys

import numpy as np

DT = 0.01
ALPHA, EPS, TAU_I, IMAX, D_W = 1.0, 2.0, 0.05, 50.0, 0.1
TAU_D, TAU_F, U = 1.5, 1.0, 0.6
PSI_SS, PSI_MAX, TAU_PSI, BETA, X_PSI = 0.1, 4.0, 10.0, 1.0, 10.0
C1, C2, SIGMA, THETA_D = 0.1, 20.0, 0.1, math.radians(10.0)
TAU_E, ETA = 0.2, 0.1          # the golden trace's learning parameters
REPLAY = True


def sig(a):
    return 1.0 / (1.0 + np.exp(-a))


def setup():
    cols = np.arange(10)
    cx = np.tile(-0.9 + 0.2 * cols, 10)          # k = row*10 + col, col 0 west
    cy = np.repeat(0.9 - 0.2 * cols, 10)         # row 0 north
    wp = np.zeros((100, 100))
    for j in range(100):
        r, c = divmod(j, 10)
        for dr in (-1, 0, 1):
            for dc in (-1, 0, 1):
                if (dr or dc) and 0 <= r + dr < 10 and 0 <= c + dc < 10:
                    wp[j, (r + dr) * 10 + c + dc] = 1.0
        wp[j] *= 8.0 / wp[j].sum()
    th = np.radians(5.0 * np.arange(72))
    return cx, cy, wp, th


def normalise(w):
    w = np.where(w < 0, 0.0, w)
    return w / np.linalg.norm(w, axis=0)


def run(rows, w0):
    cx, cy, wp, thi = setup()
    I = np.zeros(100); x = np.zeros(100); psi = np.full(100, PSI_SS)
    D = np.ones(100); F = np.full(100, U); Ip = np.zeros(100)
    yt = np.zeros(72); y = np.zeros(72); e = np.zeros((72, 100)); W = w0.copy()
    in_reward, tr, T, prev_r = False, 0.0, np.zeros((72, 100)), 0
    rec = []
    for (t, px, py, theta, R) in rows:
        R = int(R)
        if R < 0:
            if prev_r >= 0:
                for _ in range(50):
                    W = normalise(W + DT * (ETA / SIGMA ** 2) * (-1) * e)
                e = np.zeros((72, 100)); psi = np.full(100, PSI_SS); in_reward = False
            prev_r = R
            rec.append((t, I.copy(), x.copy(), psi.copy(), D.copy(), F.copy(), Ip.copy(), yt.copy(), y.copy()))
            continue
        prev_r = R
        xp, Dp, Fp, psip, ytp, yp, ep = x.copy(), D.copy(), F.copy(), psi.copy(), yt.copy(), y.copy(), e.copy()
        if R > 0 and not in_reward:
            in_reward, tr = True, 0.0
            T = 0.1 * np.sign(ep)
        if R == 0:
            I = I + DT / TAU_I * (-I + Ip)
        else:
            tr += DT
            P = Ip if (REPLAY and 1.0 < tr < 1.1) else np.zeros(100)
            I = I + DT / TAU_I * (-I + psip * (wp @ (xp * Dp * Fp)) + P)
        x = np.clip(ALPHA * (I - EPS), 0.0, 100.0)
        psi = np.minimum(psip + DT * ((PSI_SS - psip) / TAU_PSI + (PSI_MAX - 1) / (1 + np.exp(-BETA * (xp - X_PSI)))), PSI_MAX)
        D = Dp + DT * ((1 - Dp) / TAU_D - xp * Dp * Fp)
        F = Fp + DT * ((U - Fp) / TAU_F + U * (1 - Fp) * xp)
        if R == 0:
            Ip = IMAX * np.exp(-((px - cx) ** 2 + (py - cy) ** 2) / (2 * D_W ** 2))
            yt = sig(C1 * (W @ xp - C2))
            d = (theta - thi + math.pi) % (2 * math.pi) - math.pi
            y = np.exp(-d ** 2 / THETA_D ** 2)
        else:
            Wn = normalise(W + DT * (ETA / SIGMA ** 2) * R * ep)
            yt = sig(C1 * (W @ xp - C2))
            y = yt + sig(C1 * ((W + T) @ xp - C2))
            W = Wn
        e = ep + DT * (-ep / TAU_E + np.outer((yp - ytp) * ytp * (1 - ytp), xp))
        if R > 0 and tr > 2.0:
            psi = np.full(100, PSI_SS); e = np.zeros((72, 100)); in_reward = False
        rec.append((t, I.copy(), x.copy(), psi.copy(), D.copy(), F.copy(), Ip.copy(), yt.copy(), y.copy()))
    return rec, W, e


def trajectory():
    """Exploration through several fields, a goal visit (210 reward rows: the reset and one row
    of a new period), exploration, a wall (3 rows of -1) and more exploration."""
    rows, t = [], 0.0
    x, y, th = -0.5, 0.1, 0.4
    def add(r):
        nonlocal t
        rows.append((round(t, 10), x, y, th % (2 * math.pi), r))
        t += DT
    for k in range(150):
        add(0); x += 0.2 * math.cos(th) * DT; y += 0.2 * math.sin(th) * DT; th += 0.6 * DT
    for k in range(210):
        add(1)
    for k in range(40):
        add(0); x += 0.2 * math.cos(th) * DT; y += 0.2 * math.sin(th) * DT; th -= 0.5 * DT
    for k in range(3):
        add(-1)
    for k in range(30):
        add(0); x -= 0.1 * math.cos(th) * DT; y -= 0.1 * math.sin(th) * DT
    return rows


def write_series(path, name, rec, idx, n):
    with open(path, "w") as f:
        f.write("t," + ",".join("%s_%d" % (name, i) for i in range(n)) + "\n")
        for r in rec:
            f.write(repr(float(r[0])) + "," + ",".join(repr(float(v)) for v in r[idx]) + "\n")


def write_matrix(path, m):
    with open(path, "w") as f:
        for row in m:
            f.write(",".join(repr(float(v)) for v in row) + "\n")


if __name__ == "__main__":
    out = sys.argv[1]
    os.makedirs(out, exist_ok=True)
    rng = np.random.default_rng(20201)
    w0 = normalise(rng.random((72, 100)))
    rows = trajectory()
    with open(os.path.join(out, "trajectory.csv"), "w") as f:
        f.write("t,x,y,theta,reward\n")
        for r in rows:
            f.write("%r,%r,%r,%r,%d\n" % (r[0], r[1], r[2], r[3], r[4]))
    write_matrix(os.path.join(out, "weights.csv"), w0)
    rec, W, e = run(rows, w0)
    for name, idx, n in (("currents", 1, 100), ("rates", 2, 100), ("psi", 3, 100), ("stp_d", 4, 100),
                         ("stp_f", 5, 100), ("place_input", 6, 100), ("action_mean", 7, 72), ("action", 8, 72)):
        write_series(os.path.join(out, "golden_%s.csv" % name), name, rec, idx, n)
    write_matrix(os.path.join(out, "golden_weights_final.csv"), W)
    write_matrix(os.path.join(out, "golden_elig_final.csv"), e)
