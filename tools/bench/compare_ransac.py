#!/usr/bin/python3
"""Time of epirect's robust F and rectification beside OpenCV's robust F,
on the same synthetic matches, in one run.

usage: compare_ransac.py [--epirect PATH] [--matches N] [--outliers FRAC]
                         [--iterations K] [--rounds R] [--seed S]

The matches: N points (default 1000) seen by two cameras 1920x1080 (f =
1.2 w, second camera rotated 4 deg about (0.1, 1, 0.05) and moved mostly
sideways), 0.3 px Gaussian noise, a fraction FRAC (default 0.3) of them
with a uniformly random right point; plus 300 held-out noise-free matches
of the same scene for scoring. Written to a temporary file, then in R
alternating rounds (default 3):

  epirect  `epirect bench --matches FILE --iterations K` (--size 64x48: the
           remap part of bench kept small):
           fundamental.median_ms (epr_fundamental_ransac, seeds 1..K) and
           rectify.median_ms (epr_rectify_uncalibrated)
  OpenCV   cv2.findFundamentalMat(FM_RANSAC, 1 px, 0.99) and USAC_DEFAULT,
           K runs each after cv2.setRNGSeed(k), one thread; median

Reported: the medians over rounds, the ratios epirect / FM_RANSAC (target
<= 1.0 for F, and rectify <= 2.0 x FM_RANSAC's F time), and the held-out RMS
Sampson distance of each F (epirect's from `epirect fundamental --seed 1`).

Benchmark helper only: not a build or test dependency. Needs Debian's
python3-opencv (and numpy); run with /usr/bin/python3:
  /usr/bin/python3 tools/bench/compare_ransac.py --epirect build/tools/epirect
"""
import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time

try:
    import cv2
    import numpy as np
except ImportError as e:
    print("compare_ransac.py: %s. This benchmark needs OpenCV for Python and numpy (Debian: "
          "apt-get install python3-opencv python3-numpy) and runs with /usr/bin/python3."
          % e, file=sys.stderr)
    sys.exit(2)

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'eval'))
import score  # noqa: E402  (tools/eval/score.py: the one Sampson distance of the scripts)

W, H = 1920, 1080


def scene(rng, n, noise, outliers):
    """n matches (x0 y0 x1 y1), the first round(outliers*n) replaced by
    random right points, shuffled."""
    f, cx, cy = 1.2 * W, (W - 1) / 2.0, (H - 1) / 2.0
    a = np.array([0.1, 1.0, 0.05])
    a /= np.linalg.norm(a)
    th = math.radians(4.0)
    X = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    R = np.eye(3) + math.sin(th) * X + (1 - math.cos(th)) * (X @ X)
    C = np.array([1.0, 0.05, 0.1])
    out = []
    while len(out) < n:
        u, v, z = rng.uniform(0, W - 1), rng.uniform(0, H - 1), rng.uniform(4, 12)
        Xc = R @ (np.array([(u - cx) / f * z, (v - cy) / f * z, z]) - C)
        if Xc[2] <= 0:
            continue
        x1, y1 = f * Xc[0] / Xc[2] + cx, f * Xc[1] / Xc[2] + cy
        if 0 <= x1 <= W - 1 and 0 <= y1 <= H - 1:
            out.append([u, v, x1, y1])
    m = np.array(out) + noise * rng.standard_normal((n, 4))
    k = int(round(outliers * n))
    m[:k, 2] = rng.uniform(0, W - 1, k)
    m[:k, 3] = rng.uniform(0, H - 1, k)
    rng.shuffle(m)
    return np.clip(m, 0, [W - 1, H - 1, W - 1, H - 1])


def opencv_ms(m, method, iters):
    a, b = m[:, :2].copy(), m[:, 2:].copy()
    t, F = [], None
    for k in range(iters):
        cv2.setRNGSeed(k)
        t0 = time.perf_counter()
        F, _ = cv2.findFundamentalMat(a, b, method, 1.0, 0.99)
        t.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(t), F


def epirect_ms(exe, path, iters):
    out = subprocess.run([exe, "bench", "--matches", path, "--size", "64x48",
                          "--iterations", str(iters)], check=True, capture_output=True, text=True).stdout
    d = json.loads(out)
    return d["fundamental"]["median_ms"], d["rectify"]["median_ms"], d


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--epirect", default="build/tools/epirect")
    ap.add_argument("--matches", type=int, default=1000)
    ap.add_argument("--outliers", type=float, default=0.3)
    ap.add_argument("--iterations", type=int, default=15)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--seed", type=int, default=12345)
    a = ap.parse_args()
    cv2.setNumThreads(1)
    rng = np.random.default_rng(a.seed)
    m = scene(rng, a.matches, 0.3, a.outliers)
    test = scene(rng, 300, 0.0, 0.0)
    fd, path = tempfile.mkstemp(suffix=".txt")
    with os.fdopen(fd, "w") as f:
        np.savetxt(f, m, fmt="%.6f")
    try:
        rows = {"epirect F": [], "epirect rectify": [], "FM_RANSAC": [], "USAC_DEFAULT": []}
        Fs = {}
        for _ in range(a.rounds):
            f_ms, r_ms, _ = epirect_ms(a.epirect, path, a.iterations)
            rows["epirect F"].append(f_ms)
            rows["epirect rectify"].append(r_ms)
            for name, meth in (("FM_RANSAC", cv2.FM_RANSAC), ("USAC_DEFAULT", cv2.USAC_DEFAULT)):
                ms, Fs[name] = opencv_ms(m, meth, a.iterations)
                rows[name].append(ms)
        out = json.loads(subprocess.run([a.epirect, "fundamental", "--matches", path, "--json", "-"],
                                        check=True, capture_output=True, text=True).stdout)
        Fs["epirect F"] = np.array(out["F"]).reshape(3, 3)
    finally:
        os.unlink(path)
    med = {k: statistics.median(v) for k, v in rows.items()}
    base = med["FM_RANSAC"]
    print("%d matches, %.0f%% outliers, %d runs x %d rounds (medians)" %
          (a.matches, 100 * a.outliers, a.iterations, a.rounds))
    print("%-16s %9s %9s %12s" % ("", "ms", "ratio", "held-out px"))
    for k in ("epirect F", "FM_RANSAC", "USAC_DEFAULT", "epirect rectify"):
        ho = "%.3f" % score.sampson_rms(Fs[k], test.tolist()) if k in Fs and Fs[k] is not None else "-"
        print("%-16s %9.2f %9.2f %12s" % (k, med[k], med[k] / base, ho))
    ok = med["epirect F"] <= base and med["epirect rectify"] <= 2.0 * base
    print("targets (F <= 1.0x FM_RANSAC, rectify <= 2.0x): %s" % ("PASS" if ok else "FAIL"))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
