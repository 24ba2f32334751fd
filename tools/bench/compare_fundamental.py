#!/usr/bin/python3
"""Held-out accuracy of epirect's fundamental matrix (and, with --rectify,
its rectification) beside OpenCV's, measured here on the same files.

usage: compare_fundamental.py [PAIRS_DIR] [--epirect PATH] [--seeds 20]
                              [--opencv-seeds 20] [--rectify] [--only NAME ...]

PAIRS_DIR (default tools/eval/pairs) holds one directory per pair with
fit.txt (matches given to the estimators, with outliers), test.txt (held-out
inlier matches, used only for scoring) and meta.json (width, height, F_true
where known); see tools/eval/README.md. For every pair:

  epirect   `epirect fundamental --matches fit.txt --seed S --json -` for
            S = 1..SEEDS; the figure is the held-out RMS Sampson distance of
            seed 1 (the default), with the median and worst over all seeds
  OpenCV    cv2.findFundamentalMat(fit, FM_RANSAC, 1 px, 0.99) after
            cv2.setRNGSeed(S), S = 0..OPENCV_SEEDS-1; the figure is the median
            over those seeds (its RANSAC draws differ from run to run)
  truth     meta.json's F_true, where there is one

The scoring functions are tools/eval/score.py's (Sampson distance: see there).

Targets (PASS/FAIL per pair, against OpenCV's median measured here):
  synth_*   epirect <= 0.6 x OpenCV
  real      epirect <= max(0.9 x OpenCV, 1.1 x truth) (truth where known);
            and held-out RMS < 1 px for every one of the SEEDS seeds
Exit status 0 when every target is met, 1 otherwise, 2 when OpenCV is missing.

--rectify adds a second table: `epirect rectify --matches fit.txt --size WxH
--json -` beside cv2.stereoRectifyUncalibrated on OpenCV's RANSAC F and its
inliers (one per OpenCV seed, the median of each figure), both scored by
score.py's rect_figures (norm = normalised vertical disparity, orth =
Mallon-Whelan orthogonality error).

Benchmark helper only: not a build or test dependency. Needs Debian's
python3-opencv (and numpy); run with /usr/bin/python3:
  /usr/bin/python3 tools/bench/compare_fundamental.py --epirect build/tools/epirect
"""
import argparse
import math
import os
import statistics
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.dont_write_bytecode = True  # no __pycache__ left in the source tree
sys.path.insert(0, os.path.join(HERE, '..', 'eval'))
import score  # noqa: E402  (tools/eval/score.py: pairs, matches, figures)

try:
    import cv2
    import numpy as np
except ImportError as e:
    print('compare_fundamental.py: %s. This benchmark needs OpenCV for Python (Debian: '
          'apt-get install python3-opencv) and runs with /usr/bin/python3; epirect alone '
          'is scored without it by tools/eval/score.py.' % e, file=sys.stderr)
    sys.exit(2)


def opencv_F(fit, seed):
    """OpenCV's RANSAC F (9 numbers, row-major) and inlier flags, or (None, None)."""
    pts = np.array(fit, dtype=np.float64)
    cv2.setRNGSeed(seed)
    F, mask = cv2.findFundamentalMat(pts[:, :2], pts[:, 2:4], cv2.FM_RANSAC, 1.0, 0.99)
    if F is None or F.shape != (3, 3):
        return None, None   # OpenCV may return several stacked 3x3 (7-point) or none
    return [float(v) for v in F.reshape(-1)], [bool(v) for v in mask.ravel()]


def opencv_rectify(fit, F, inliers, width, height):
    """cv2.stereoRectifyUncalibrated on the inliers: (H_left, H_right) or None."""
    pts = np.array([m for m, keep in zip(fit, inliers) if keep], dtype=np.float64)
    ok, H0, H1 = cv2.stereoRectifyUncalibrated(pts[:, :2], pts[:, 2:4],
                                               np.array(F, dtype=np.float64).reshape(3, 3),
                                               (width, height))
    if not ok:
        return None
    return [float(v) for v in H0.reshape(-1)], [float(v) for v in H1.reshape(-1)]


def epirect_json(exe, args):
    return score.run_json([exe] + args + ['--json', '-'])


def fmt(v, w=7):
    return ('%*.4f' % (w, v)) if v is not None and math.isfinite(v) else '%*s' % (w, '-')


def compare_F(args, names):
    print('held-out RMS Sampson distance (px) on test.txt; OpenCV = median over %d RNG seeds'
          % args.opencv_seeds)
    print('%-19s %7s %7s %7s %3s | %7s %7s | %6s | %s' % (
        'pair', 'epi s1', 'median', 'worst', '<1', 'OpenCV', 'truth', 'r/cv', 'target'))
    all_ok = True
    ratios_syn, ratios_real = [], []
    for name in names:
        d, meta, test = score.load_pair(args.pairs, name)
        fit = score.load_matches(os.path.join(d, 'fit.txt'))
        real = not name.startswith('synth_')
        errs, fails = [], []
        for s in range(1, args.seeds + 1):
            js, err = epirect_json(args.epirect, ['fundamental', '--matches', os.path.join(d, 'fit.txt'),
                                                  '--seed', str(s)])
            if js is None:
                fails.append('seed %d: %s' % (s, err))
            errs.append(score.sampson_rms(js['F'], test) if js else math.inf)
        cv = []
        for s in range(args.opencv_seeds):
            F, _ = opencv_F(fit, s)
            cv.append(score.sampson_rms(F, test) if F is not None else math.inf)
        cv_med = statistics.median(cv)
        truth = score.truth_rms(meta, test)
        e1 = errs[0]
        under1 = sum(1 for e in errs if e < 1.0)
        if real:
            bound = max(0.9 * cv_med, 1.1 * truth) if truth is not None else 0.9 * cv_med
        else:
            bound = 0.6 * cv_med
        ok = e1 <= bound and not fails and (under1 == len(errs) or not real)
        all_ok = all_ok and ok
        (ratios_real if real else ratios_syn).append(e1 / cv_med)
        print('%-19s %s %s %s %3d | %s %s | %6.3f | %s' % (
            name, fmt(e1), fmt(statistics.median(errs)), fmt(max(errs)), under1,
            fmt(cv_med), fmt(truth), e1 / cv_med, 'PASS' if ok else 'FAIL'))
        for f in fails[:3]:
            print('    epirect failed: %s' % f)
    if ratios_syn:
        print('synthetic: epirect / OpenCV median %.3f, worst %.3f (target <= 0.6)'
              % (statistics.median(ratios_syn), max(ratios_syn)))
    if ratios_real:
        print('real: epirect / OpenCV %s' % ', '.join('%.3f' % r for r in ratios_real))
    return all_ok


def compare_rectify(args, names):
    print('\nrectification on test.txt: epirect rectify vs OpenCV stereoRectifyUncalibrated '
          '(median over %d seeds)' % args.opencv_seeds)
    print('%-19s | %7s %7s %7s | %7s %7s %7s | %3s' % (
        'pair', 'e.rect', 'e.norm', 'e.orth', 'cv.rect', 'cv.norm', 'cv.orth', 'cv ok'))
    wins = 0
    for name in names:
        d, meta, test = score.load_pair(args.pairs, name)
        fit = score.load_matches(os.path.join(d, 'fit.txt'))
        w, h = meta['width'], meta['height']
        js, err = epirect_json(args.epirect, ['rectify', '--matches', os.path.join(d, 'fit.txt'),
                                              '--size', '%dx%d' % (w, h)])
        ours = score.rect_figures(js['H_left'], js['H_right'], test, w, h) if js else None
        cv = []
        for s in range(args.opencv_seeds):
            F, inl = opencv_F(fit, s)
            Hs = opencv_rectify(fit, F, inl, w, h) if F is not None else None
            if Hs is not None:
                cv.append(score.rect_figures(Hs[0], Hs[1], test, w, h))
        med = {k: statistics.median(r[k] for r in cv) for k in ('rect', 'norm', 'orth')} if cv else None
        if ours and med and ours['norm'] <= med['norm']:
            wins += 1
        print('%-19s | %s %s %s | %s %s %s | %2d/%-2d' % (
            name, *(fmt(ours[k] if ours else None) for k in ('rect', 'norm', 'orth')),
            *(fmt(med[k] if med else None) for k in ('rect', 'norm', 'orth')), len(cv), args.opencv_seeds))
        if err:
            print('    epirect failed: %s' % err)
    print('normalised vertical disparity at or below OpenCV on %d of %d pairs' % (wins, len(names)))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('pairs', nargs='?', default=os.path.join(HERE, '..', 'eval', 'pairs'),
                    help='directory of pairs (default tools/eval/pairs)')
    ap.add_argument('--epirect', default='build/tools/epirect')
    ap.add_argument('--seeds', type=int, default=20, help='epirect seeds 1..N (default 20)')
    ap.add_argument('--opencv-seeds', type=int, default=20, help='OpenCV RNG seeds 0..N-1 (default 20)')
    ap.add_argument('--rectify', action='store_true', help='also compare the rectification')
    ap.add_argument('--only', nargs='*', help='pair names to run')
    args = ap.parse_args()
    names = score.pair_names(args.pairs, args.only)
    if not names:
        print('no pairs in %s' % args.pairs)
        return 1
    all_ok = compare_F(args, names)
    if args.rectify:
        compare_rectify(args, names)
    print('ALL TARGETS MET' if all_ok else 'SOME TARGETS MISSED')
    return 0 if all_ok else 1


if __name__ == '__main__':
    sys.exit(main())
