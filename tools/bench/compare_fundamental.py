#!/usr/bin/python3
"""Held-out accuracy of epirect's fundamental matrix beside OpenCV's.

usage: compare_fundamental.py PAIRS_DIR [--epirect PATH] [--anchors FILE]
                              [--seeds 20] [--opencv-seeds 20] [--only NAME ...]

PAIRS_DIR holds one directory per pair with fit.txt (matches given to the
estimators, with outliers) and test.txt (held-out inlier matches, used only
for scoring). For every pair:

  epirect   `epirect fundamental --matches fit.txt --seed S --json -` for
            S = 1..SEEDS; the figure is the held-out RMS Sampson distance of
            seed 1 (the default), with the median and worst over all seeds
  OpenCV    cv2.findFundamentalMat(fit, FM_RANSAC, 1 px, 0.99) after
            cv2.setRNGSeed(S), S = 0..OPENCV_SEEDS-1; the figure is the median
            over those seeds (its RANSAC draws differ from run to run)
  anchors   from --anchors (e.g. /work/shared/eval/anchors.json), where
            present: OpenCV's figure measured by the evaluation
            (opencv_F_test_sampson_rms) and the true F's
            (truth_F_test_sampson_rms)

Sampson distance of a match (x0, x1), x1^T F x0 = 0, pixels:
  (x1^T F x0)^2 / ((F x0)_1^2 + (F x0)_2^2 + (F^T x1)_1^2 + (F^T x1)_2^2)
RMS = sqrt(mean over test.txt of that).

Targets (PASS/FAIL per pair, checked against OpenCV's median here AND the
anchor figure when there is one):
  synth_*   epirect <= 0.6 x OpenCV
  real      epirect <= max(0.9 x OpenCV, 1.1 x truth) (truth where known);
            and held-out RMS < 1 px for every one of the SEEDS seeds
Exit status 0 when every target is met, 1 otherwise.

Benchmark helper only: not a build or test dependency. Needs Debian's
python3-opencv (and numpy); run with /usr/bin/python3.
"""
import argparse
import json
import math
import os
import statistics
import subprocess
import sys

import cv2
import numpy as np


def load_matches(path):
    rows = []
    with open(path) as f:
        for line in f:
            line = line.strip()
            if line and not line.startswith('#'):
                rows.append([float(v) for v in line.split()[:4]])
    return rows


def sampson_rms(F, matches):
    acc = 0.0
    for x0, y0, x1, y1 in matches:
        a = (F[0] * x0 + F[1] * y0 + F[2], F[3] * x0 + F[4] * y0 + F[5], F[6] * x0 + F[7] * y0 + F[8])
        b = (F[0] * x1 + F[3] * y1 + F[6], F[1] * x1 + F[4] * y1 + F[7])
        e = x1 * a[0] + y1 * a[1] + a[2]
        den = a[0] ** 2 + a[1] ** 2 + b[0] ** 2 + b[1] ** 2
        acc += e * e / den if den > 0 else (0.0 if e == 0 else math.inf)
    return math.sqrt(acc / len(matches))


def epirect_F(exe, fit_path, seed):
    cmd = [exe, 'fundamental', '--matches', fit_path, '--seed', str(seed), '--json', '-']
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    try:
        js = json.loads(p.stdout)
    except ValueError:
        return None, 'exit %d, no JSON: %s' % (p.returncode, p.stderr.strip()[:100])
    if p.returncode != 0 or js.get('status') != 'ok':
        return None, 'exit %d: %s %s' % (p.returncode, js.get('status'), js.get('message', ''))
    return js['F'], None


def opencv_F(fit, seed):
    pts = np.array(fit, dtype=np.float64)
    cv2.setRNGSeed(seed)
    F, _ = cv2.findFundamentalMat(pts[:, :2], pts[:, 2:4], cv2.FM_RANSAC, 1.0, 0.99)
    if F is None or F.shape != (3, 3):
        return None   # OpenCV may return several stacked 3x3 (7-point) or none
    return [float(v) for v in F.reshape(-1)]


def fmt(v, w=7):
    return ('%*.4f' % (w, v)) if v is not None and math.isfinite(v) else '%*s' % (w, '-')


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('pairs', help='directory of pairs (fit.txt, test.txt each)')
    ap.add_argument('--epirect', default='build/tools/epirect')
    ap.add_argument('--anchors', help='anchors.json of the evaluation (optional)')
    ap.add_argument('--seeds', type=int, default=20, help='epirect seeds 1..N (default 20)')
    ap.add_argument('--opencv-seeds', type=int, default=20, help='OpenCV RNG seeds 0..N-1 (default 20)')
    ap.add_argument('--only', nargs='*', help='pair names to run')
    args = ap.parse_args()
    anchors = {}
    if args.anchors:
        with open(args.anchors) as f:
            anchors = json.load(f)
    names = sorted(n for n in os.listdir(args.pairs)
                   if os.path.exists(os.path.join(args.pairs, n, 'fit.txt'))
                   and os.path.exists(os.path.join(args.pairs, n, 'test.txt')))
    if args.only:
        names = [n for n in names if n in args.only]
    if not names:
        print('no pairs in %s' % args.pairs)
        return 1
    print('held-out RMS Sampson distance (px) on test.txt; OpenCV = median over %d RNG seeds'
          % args.opencv_seeds)
    print('%-19s %7s %7s %7s %3s | %7s %7s %7s | %6s %6s | %s' % (
        'pair', 'epi s1', 'median', 'worst', '<1', 'OpenCV', 'anchor', 'truth', 'r/cv', 'r/anc', 'target'))
    all_ok = True
    ratios_syn, ratios_real = [], []
    for name in names:
        d = os.path.join(args.pairs, name)
        fit = load_matches(os.path.join(d, 'fit.txt'))
        test = load_matches(os.path.join(d, 'test.txt'))
        real = not name.startswith('synth_')
        errs, fails = [], []
        for s in range(1, args.seeds + 1):
            F, err = epirect_F(args.epirect, os.path.join(d, 'fit.txt'), s)
            if F is None:
                fails.append('seed %d: %s' % (s, err))
                errs.append(math.inf)
            else:
                errs.append(sampson_rms(F, test))
        cv = []
        for s in range(args.opencv_seeds):
            F = opencv_F(fit, s)
            cv.append(sampson_rms(F, test) if F is not None else math.inf)
        cv_med = statistics.median(cv)
        an = anchors.get(name, {})
        anc = an.get('opencv_F_test_sampson_rms')
        truth = an.get('truth_F_test_sampson_rms')
        e1 = errs[0]
        under1 = sum(1 for e in errs if e < 1.0)
        verdicts = []
        for label, ref in (('cv', cv_med), ('anchor', anc)):
            if ref is None:
                continue
            if real:
                bound = max(0.9 * ref, 1.1 * truth) if truth is not None else 0.9 * ref
            else:
                bound = 0.6 * ref
            verdicts.append(e1 <= bound)
        ok = all(verdicts) and not fails
        if real:
            ok = ok and under1 == len(errs)
        all_ok = all_ok and ok
        (ratios_real if real else ratios_syn).append(e1 / cv_med)
        print('%-19s %s %s %s %3d | %s %s %s | %6.3f %6s | %s' % (
            name, fmt(e1), fmt(statistics.median(errs)), fmt(max(errs)), under1,
            fmt(cv_med), fmt(anc), fmt(truth), e1 / cv_med,
            ('%6.3f' % (e1 / anc)) if anc else '-',
            'PASS' if ok else 'FAIL'))
        for f in fails[:3]:
            print('    epirect failed: %s' % f)
    if ratios_syn:
        print('synthetic: epirect / OpenCV median %.3f, worst %.3f (target <= 0.6)'
              % (statistics.median(ratios_syn), max(ratios_syn)))
    if ratios_real:
        print('real: epirect / OpenCV %s' % ', '.join('%.3f' % r for r in ratios_real))
    print('ALL TARGETS MET' if all_ok else 'SOME TARGETS MISSED')
    return 0 if all_ok else 1


if __name__ == '__main__':
    sys.exit(main())
