#!/usr/bin/python3
"""Compare epirect's fixed-point remap with OpenCV's cv2.warpPerspective.

Speed: single-thread INTER_LINEAR throughput of OpenCV and `epirect bench`
(whole-frame driver), measured alternately in the same run, on the same
homography (3 deg about the axis (0.8, 0.6, 0.2) through the optical centre,
f = 1.2 * width). Reports the median of the per-round ratios.

With --lib PATH (libepirect.so) both run in this process instead and each
frame is timed by this thread's CPU time (time.thread_time), so the ratio
holds on a loaded machine; epirect is called through ctypes on the same H,
frame driver (epr_remap_frame), the same kernel `epirect bench` chooses.

Accuracy (optional, --accuracy): a smooth textured test picture warped by
`epirect warp` and by OpenCV, each compared with a double-precision bilinear
reference at the exact projected positions (max and RMS grey-level error).

Benchmark helper only: installs nothing and is no build or test dependency.
Needs Debian's python3-opencv and python3-numpy (exit status 2 with a message
when they are missing); run with /usr/bin/python3:
  /usr/bin/python3 tools/bench/compare_opencv.py --epirect build/tools/epirect
  /usr/bin/python3 tools/bench/compare_opencv.py --lib build/libepirect.so --rounds 7
"""
import argparse
import ctypes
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
    print("compare_opencv.py: %s. This benchmark needs OpenCV for Python and numpy (Debian: "
          "apt-get install python3-opencv python3-numpy) and runs with /usr/bin/python3; "
          "`epirect bench` alone needs neither." % e, file=sys.stderr)
    sys.exit(2)


def bench_homography(w, h, deg=3.0):
    f = 1.2 * w
    K = np.array([[f, 0, (w - 1) / 2.0], [0, f, (h - 1) / 2.0], [0, 0, 1.0]])
    a = np.array([0.8, 0.6, 0.2])
    a = a / np.linalg.norm(a)
    th = math.radians(deg)
    X = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    R = np.eye(3) + math.sin(th) * X + (1 - math.cos(th)) * (X @ X)
    return K @ R @ np.linalg.inv(K)


def texture(w, h, channels, seed=1):
    rng = np.random.default_rng(seed)
    img = rng.integers(0, 256, size=(h, w, channels), dtype=np.uint8)
    return img[:, :, 0] if channels == 1 else img


def opencv_mpix(img, H, iters, clock=time.perf_counter):
    h, w = img.shape[:2]
    cv2.warpPerspective(img, H, (w, h), flags=cv2.INTER_LINEAR)  # warm up
    t = []
    for _ in range(iters):
        t0 = clock()
        cv2.warpPerspective(img, H, (w, h), flags=cv2.INTER_LINEAR,
                            borderMode=cv2.BORDER_CONSTANT, borderValue=0)
        t.append(clock() - t0)
    return w * h / statistics.median(t) / 1e6


class RemapParams(ctypes.Structure):
    """epr_remap_params (include/epirect/remap.h)"""
    _fields_ = [("src_width", ctypes.c_int), ("src_height", ctypes.c_int), ("dst_width", ctypes.c_int),
                ("dst_height", ctypes.c_int), ("format", ctypes.c_int), ("border", ctypes.c_int),
                ("fill", ctypes.c_uint16 * 4), ("max_ring_rows", ctypes.c_int), ("max_error_px", ctypes.c_double)]


class LibRemap:
    """One epirect plan for img's size and format (0 gray8, 1 rgb8) and H, run by epr_remap_frame."""

    def __init__(self, lib, img, H):
        h, w = img.shape[:2]
        fmt = 0 if img.ndim == 2 else 1
        size = ctypes.c_size_t()
        self.lib, self.p, self.plan = lib, RemapParams(), ctypes.c_void_p()
        self.src = np.ascontiguousarray(img)
        self.dst = np.empty_like(self.src)
        self.row = self.src.strides[0]
        mat = (ctypes.c_double * 9)(*[float(c) for c in H.ravel()])
        st = lib.epr_remap_params_default(ctypes.byref(self.p), w, h, w, h, fmt)
        st = st or lib.epr_remap_plan_size(ctypes.byref(self.p), ctypes.byref(size))
        self.plan_mem = ctypes.create_string_buffer(max(size.value, 1))
        st = st or lib.epr_remap_plan_init(mat, ctypes.byref(self.p), self.plan_mem, size,
                                           ctypes.byref(self.plan))
        st = st or lib.epr_remap_scratch_size(self.plan, ctypes.byref(size))
        if st:
            raise RuntimeError("epirect plan set-up failed: status %d" % st)
        self.scratch = ctypes.create_string_buffer(max(size.value, 1))
        self.scratch_bytes = size

    def run(self):
        st = self.lib.epr_remap_frame(self.plan, self.src.ctypes.data_as(ctypes.c_void_p), ctypes.c_size_t(self.row),
                                      self.dst.ctypes.data_as(ctypes.c_void_p), ctypes.c_size_t(self.row),
                                      self.scratch, self.scratch_bytes)
        if st:
            raise RuntimeError("epr_remap_frame failed: status %d" % st)


def lib_mpix(rm, iters):
    rm.run()  # warm up
    t = []
    for _ in range(iters):
        t0 = time.thread_time()
        rm.run()
        t.append(time.thread_time() - t0)
    h, w = rm.src.shape[:2]
    return w * h / statistics.median(t) / 1e6


def load_lib(path):
    try:
        lib = ctypes.CDLL(path)
    except OSError as e:
        print("compare_opencv.py: --lib: %s" % e, file=sys.stderr)
        sys.exit(2)
    lib.epr_remap_plan_init.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t,
                                        ctypes.c_void_p]
    lib.epr_remap_scratch_size.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
    lib.epr_remap_frame.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t, ctypes.c_void_p,
                                    ctypes.c_size_t, ctypes.c_void_p, ctypes.c_size_t]
    return lib


def epirect_bench(exe, w, h, iters):
    out = subprocess.run([exe, "bench", "--size", "%dx%d" % (w, h), "--iterations", str(iters)],
                         check=True, capture_output=True, text=True).stdout
    return json.loads(out)


def smooth_picture(w, h, channels):
    y, x = np.mgrid[0:h, 0:w].astype(np.float64)
    planes = []
    for c in range(channels):
        s = 0.5 + 0.12 * np.sin(0.031 * x + 0.017 * y + c) + 0.1 * np.sin(0.013 * x - 0.041 * y + 2 * c) \
            + 0.08 * np.sin(0.07 * x + 0.05 * y + 1.3 * c)
        planes.append(np.clip(np.floor(s * 255 + 0.5), 0, 255))
    img = np.stack(planes, axis=-1).astype(np.uint8)
    return img[:, :, 0] if channels == 1 else img


def double_reference(img, H, fill=0.0):
    """Bilinear at the exact position, constant border, rounded."""
    h, w = img.shape[:2]
    G = np.linalg.inv(H)
    v, u = np.mgrid[0:h, 0:w].astype(np.float64)
    W = G[2, 0] * u + G[2, 1] * v + G[2, 2]
    x = (G[0, 0] * u + G[0, 1] * v + G[0, 2]) / W
    y = (G[1, 0] * u + G[1, 1] * v + G[1, 2]) / W
    x0 = np.floor(x); y0 = np.floor(y)
    fx = x - x0; fy = y - y0
    x0 = x0.astype(np.int64); y0 = y0.astype(np.int64)
    src = img.astype(np.float64)
    if src.ndim == 2:
        src = src[:, :, None]

    def tap(xx, yy):
        inside = (xx >= 0) & (xx < w) & (yy >= 0) & (yy < h)
        out = np.full(xx.shape + (src.shape[2],), fill)
        out[inside] = src[yy[inside], xx[inside]]
        return out

    fx = fx[:, :, None]; fy = fy[:, :, None]
    ref = (1 - fy) * ((1 - fx) * tap(x0, y0) + fx * tap(x0 + 1, y0)) + \
        fy * ((1 - fx) * tap(x0, y0 + 1) + fx * tap(x0 + 1, y0 + 1))
    # only pixels whose position has every tap inside: borders treated alike
    interior = (x >= 0) & (x <= w - 1) & (y >= 0) & (y <= h - 1)
    return np.floor(ref + 0.5).reshape(img.shape), interior


def accuracy(exe, w, h):
    H = bench_homography(w, h)
    res = {}
    with tempfile.TemporaryDirectory() as d:
        for name, ch in (("gray8", 1), ("rgb8", 3)):
            img = smooth_picture(w, h, ch)
            ref, interior = double_reference(img, H)
            ocv = cv2.warpPerspective(img, H, (w, h), flags=cv2.INTER_LINEAR)
            pin, pout = os.path.join(d, "in.png"), os.path.join(d, "out.png")
            cv2.imwrite(pin, img if ch == 1 else img[:, :, ::-1])
            hs = ",".join("%.17g" % c for c in H.ravel())
            subprocess.run([exe, "warp", pin, "-H", hs, "-o", pout], check=True, capture_output=True)
            ours = cv2.imread(pout, cv2.IMREAD_UNCHANGED)
            if ch == 3:
                ours = ours[:, :, ::-1]
            m = interior if ch == 1 else interior[:, :, None].repeat(3, axis=2)
            r = {}
            for who, out in (("epirect", ours), ("opencv", ocv)):
                diff = np.abs(out.astype(np.int64) - ref.astype(np.int64))[m]
                r[who] = {"max_abs": int(diff.max()), "rms": round(float(np.sqrt(np.mean(diff ** 2.0))), 4)}
            res[name] = r
    return res


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--epirect", default="build/tools/epirect", help="path of the epirect executable")
    ap.add_argument("--size", default="1920x1080")
    ap.add_argument("--iterations", type=int, default=9, help="runs per measurement (median)")
    ap.add_argument("--rounds", type=int, default=3, help="alternating rounds (median ratio)")
    ap.add_argument("--lib", help="libepirect.so: run epirect in this process, both timed by thread CPU time")
    ap.add_argument("--accuracy", action="store_true", help="also compare accuracy (needs `epirect warp`)")
    a = ap.parse_args()
    w, h = (int(s) for s in a.size.lower().split("x"))
    cv2.setNumThreads(1)
    H = bench_homography(w, h)
    imgs = {"gray8": texture(w, h, 1), "rgb8": texture(w, h, 3)}
    rounds = []
    lib = load_lib(a.lib) if a.lib else None
    rms = {k: LibRemap(lib, v, H) for k, v in imgs.items()} if lib else None
    for _ in range(a.rounds):
        if lib:
            ocv = {k: opencv_mpix(v, H, a.iterations, time.thread_time) for k, v in imgs.items()}
            rounds.append({k: (round(lib_mpix(rms[k], a.iterations), 1), ocv[k]) for k in imgs})
            continue
        ocv = {k: opencv_mpix(v, H, a.iterations) for k, v in imgs.items()}
        ours = epirect_bench(a.epirect, w, h, a.iterations)["remap"]
        rounds.append({k: (ours[k]["mpix_per_s"], ocv[k]) for k in imgs})
    result = {"size": [w, h], "opencv_version": cv2.__version__, "opencv_threads": cv2.getNumThreads(),
              "rounds": a.rounds, "iterations": a.iterations,
              "timing": "in-process, thread CPU time" if lib else "epirect bench (wall), OpenCV wall"}
    for k in imgs:
        ratios = [r[k][0] / r[k][1] for r in rounds]
        result[k] = {"epirect_mpix_per_s": [r[k][0] for r in rounds],
                     "opencv_mpix_per_s": [round(r[k][1], 1) for r in rounds],
                     "ratio_median": round(statistics.median(ratios), 3)}
    if a.accuracy:
        result["accuracy_vs_double_bilinear"] = accuracy(a.epirect, w, h)
    json.dump(result, sys.stdout, indent=2)
    sys.stdout.write("\n")


if __name__ == "__main__":
    main()
