#!/usr/bin/python3
"""Undistortion: epirect's one streaming pass against OpenCV, same calibration, one run.

    /usr/bin/python3 tools/bench/compare_undistort.py [--epirect BUILD/tools/epirect]
                     [--size 1920x1080] [--iterations 15] [--rounds 5] [--json FILE]

OpenCV: cv2.initUndistortRectifyMap (CV_16SC2, built once, not timed) then
cv2.remap (INTER_LINEAR), the median of K frames. epirect: `epirect undistort
--iterations K` on the same image and calibration file: the median of K passes
of the frame driver on the built plan (PNG decoding and the plan excluded;
the plan's time is reported apart). Both on one thread (cv2.setNumThreads(1)).
The two alternate for R rounds (a loaded machine slows both alike within a
round): the speed ratio is the median of the rounds' ratios, the frame
times the medians of the rounds' medians; also the ratio of the fastest
rounds (the least disturbed by other load).

Accuracy: each output against a double-precision bilinear at the exact source
positions (the model evaluated in float64 here), over interior pixels (both
taps inside the source): max and RMS in grey levels.
Memory: epirect's plan + ring against the two maps (CV_16SC2: 4 bytes per
pixel; the interpolation table: 2).

cv2 and numpy only under /usr/bin/python3 (Debian python3-opencv): exits 2
with a message when missing. Calibration: Brown k1 -0.25 k2 0.08 p1 0.001
p2 -0.0005, f = 1.2 width, written with cv2.FileStorage as M1/D1.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

try:
    import cv2
    import numpy as np
except ImportError as e:
    sys.stderr.write("compare_undistort.py: needs cv2 and numpy (Debian: python3-opencv): %s\n" % e)
    sys.exit(2)

D = np.array([-0.25, 0.08, 0.001, -0.0005, 0.0])


def scene(w, h):
    """Textured grey picture: ramps, blobs, edges, fine noise (deterministic)."""
    rng = np.random.default_rng(7)
    y, x = np.mgrid[0:h, 0:w].astype(np.float64)
    img = 128 + 50 * np.sin(x / 23.0) * np.cos(y / 31.0) + 30 * np.sin((x + 2 * y) / 9.0)
    img += ((x // 40 + y // 40) % 2) * 40 - 20
    img += rng.normal(0, 6, size=img.shape)
    return np.clip(img, 0, 255).astype(np.uint8)


def exact_map(K, w, h):
    """Source position of every output pixel (new K = K), float64."""
    fx, fy, cx, cy = K[0, 0], K[1, 1], K[0, 2], K[1, 2]
    v, u = np.mgrid[0:h, 0:w].astype(np.float64)
    x = (u - cx) / fx
    y = (v - cy) / fy
    k1, k2, p1, p2, k3 = D
    r2 = x * x + y * y
    s = 1 + k1 * r2 + k2 * r2 * r2 + k3 * r2 * r2 * r2
    xd = x * s + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
    yd = y * s + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
    return fx * xd + cx, fy * yd + cy


def bilinear(img, mx, my):
    """Double bilinear at (mx, my); mask of the interior (every tap inside)."""
    h, w = img.shape
    inside = (mx >= 0) & (mx <= w - 1.000001) & (my >= 0) & (my <= h - 1.000001)
    x0 = np.clip(np.floor(mx), 0, w - 2).astype(np.int64)
    y0 = np.clip(np.floor(my), 0, h - 2).astype(np.int64)
    fx = mx - x0
    fy = my - y0
    f = img.astype(np.float64)
    top = f[y0, x0] * (1 - fx) + f[y0, x0 + 1] * fx
    bot = f[y0 + 1, x0] * (1 - fx) + f[y0 + 1, x0 + 1] * fx
    return top * (1 - fy) + bot * fy, inside


def diff(out, ref, mask):
    d = out.astype(np.float64)[mask] - ref[mask]
    return float(np.max(np.abs(d))), float(np.sqrt(np.mean(d * d)))


def timed_rounds(a, img, src, calib, out, map1, map2):
    """R rounds of (epirect K frames, cv2.remap K frames): the last outputs and
    JSON, the rounds' ratios and medians; None if epirect failed."""
    ej, eout, cout, ratios, ep_all, cv_all = None, None, None, [], [], []
    for _ in range(a.rounds):
        r = subprocess.run([a.epirect, "undistort", src, "--calib", calib, "--iterations", str(a.iterations),
                            "--json", "-", "-o", out], capture_output=True, text=True)
        if r.returncode != 0:
            sys.stderr.write("compare_undistort.py: epirect undistort failed: %s" % r.stderr)
            return None
        ej = json.loads(r.stdout)
        eout = cv2.imread(out, cv2.IMREAD_UNCHANGED)
        times = []
        for _ in range(a.iterations):
            t0 = time.perf_counter()
            cout = cv2.remap(img, map1, map2, cv2.INTER_LINEAR)
            times.append(time.perf_counter() - t0)
        cv_ms = 1e3 * sorted(times)[len(times) // 2]
        ep_all.append(ej["frame_ms_median"])
        cv_all.append(cv_ms)
        ratios.append(cv_ms / ej["frame_ms_median"])
    return ej, eout, cout, ratios, ep_all, cv_all


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--epirect", default="build/tools/epirect")
    ap.add_argument("--size", default="1920x1080")
    ap.add_argument("--iterations", type=int, default=15)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--json")
    a = ap.parse_args()
    w, h = (int(t) for t in a.size.split("x"))
    if not os.access(a.epirect, os.X_OK):
        sys.stderr.write("compare_undistort.py: %s is not an executable (--epirect)\n" % a.epirect)
        return 1
    cv2.setNumThreads(1)
    K = np.array([[1.2 * w, 0, (w - 1) / 2.0], [0, 1.2 * w, (h - 1) / 2.0], [0, 0, 1]])
    img = scene(w, h)
    with tempfile.TemporaryDirectory() as tmp:
        src, calib, out = (os.path.join(tmp, n) for n in ("in.png", "calib.yml", "out.png"))
        cv2.imwrite(src, img)
        fs = cv2.FileStorage(calib, cv2.FILE_STORAGE_WRITE)
        fs.write("M1", K)
        fs.write("D1", D.reshape(1, 5))
        fs.release()
        map1, map2 = cv2.initUndistortRectifyMap(K, D, None, K, (w, h), cv2.CV_16SC2)
        got = timed_rounds(a, img, src, calib, out, map1, map2)
        if got is None:
            return 1
        ej, eout, cout, ratios, ep_all, cv_all = got
    mx, my = exact_map(K, w, h)
    ref, mask = bilinear(img, mx, my)
    e_max, e_rms = diff(eout, ref, mask)
    c_max, c_rms = diff(cout, ref, mask)
    ep_ms = sorted(ep_all)[len(ep_all) // 2]
    cv_ms = sorted(cv_all)[len(cv_all) // 2]
    res = {
        "size": [w, h], "iterations": a.iterations, "lens": "Brown " + " ".join("%g" % v for v in D),
        "interior_pixels": int(mask.sum()),
        "epirect": {"max_diff": e_max, "rms_diff": e_rms, "frame_ms": ep_ms, "plan_ms": ej["plan_ms"],
                    "plan_bytes": ej["plan_bytes"], "ring_bytes": ej["ring_bytes"], "ring_rows": ej["ring_rows"],
                    "memory_bytes": ej["plan_bytes"] + ej["ring_bytes"]},
        "opencv": {"version": cv2.__version__, "max_diff": c_max, "rms_diff": c_rms, "frame_ms": cv_ms,
                   "maps_bytes": int(map1.nbytes + map2.nbytes)},
        "speed_ratio_epirect_vs_cv2_remap": sorted(ratios)[len(ratios) // 2],
        "speed_ratio_per_round": ratios,
        "speed_ratio_fastest_frames": min(cv_all) / min(ep_all),
        "memory_ratio_maps_vs_plan_ring": (map1.nbytes + map2.nbytes) / (ej["plan_bytes"] + ej["ring_bytes"]),
    }
    text = json.dumps(res, indent=1)
    if a.json:
        with open(a.json, "w") as f:
            f.write(text + "\n")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
