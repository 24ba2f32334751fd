#!/usr/bin/python3
"""Where books' held-out matches come from, and OpenCV SIFT's coordinates.

usage: books_heldout.py [--pairs DIR] [--epirect BIN --loo FILE ...]

Prints, for PAIRS/books (default tools/eval/pairs/books):
  1. for fit.txt and test.txt, the median distance of their points to the
     nearest OpenCV SIFT keypoint of the same image, and how many are
     within 0.01 px (a few hundredths of a px: SIFT keypoints, perhaps of
     another OpenCV build; ORB or AKAZE keypoints are 0.8-3 px off);
  2. how many test.txt matches are also in SIFT(4000)'s own match list
     (BFMatcher L2, ratio 0.8, as compare_match.py makes it), all four
     coordinates within 0.05 and 0.5 px, and how many of SIFT's matches
     are within 0.5 px of a test.txt match (what compare_match.py drops),
     and how many test.txt matches are also fit.txt matches;
  3. OpenCV SIFT's offset from the pixel-centre convention (centres at
     integers): SIFT on left.png against its mirror image (x, then y); a
     keypoint reported o px off the convention comes back, mirrored, 2 o
     below its original, so o = -median / 2.
With --loo, for each match FILE instead: the spread of books' held-out
normalised error (tools/eval/score.py's figure) over leaving out each of
its matches in turn (`epirect rectify --matches ... --seed 1`); FILE
`sift`: SIFT(4000)'s matches without those within 0.5 px of a test.txt
match (what compare_match.py scores).

Diagnosis helper only, not a build or test dependency: needs Debian's
python3-opencv (and numpy), runs with /usr/bin/python3; exit 2 without it.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
sys.dont_write_bytecode = True  # no __pycache__ left in the source tree
sys.path.insert(0, os.path.join(HERE, '..', 'eval'))
import score  # noqa: E402  (tools/eval/score.py: rect_figures)
try:
    import cv2
    import numpy as np
except ImportError as e:
    print('books_heldout.py: %s. Needs OpenCV for Python (Debian: python3-opencv), '
          'runs with /usr/bin/python3.' % e, file=sys.stderr)
    sys.exit(2)


def load(path):
    with open(path) as f:
        return np.array([[float(v) for v in ln.split()[:4]] for ln in f if ln.strip() and not ln.startswith('#')])


def nearest(pts, kps):
    return np.array([np.min(np.hypot(kps[:, 0] - p[0], kps[:, 1] - p[1])) for p in pts])


def sift_matches(a, b):
    det = cv2.SIFT_create(4000)
    ka, da = det.detectAndCompute(a, None)
    kb, db = det.detectAndCompute(b, None)
    return np.array([ka[p[0].queryIdx].pt + kb[p[0].trainIdx].pt
                     for p in cv2.BFMatcher(cv2.NORM_L2).knnMatch(da, db, k=2)
                     if len(p) == 2 and p[0].distance < 0.8 * p[1].distance])


def mirror_offset(a, axis):
    """Median (mirrored back - original) of SIFT keypoints matched across a mirror."""
    m = a[:, ::-1].copy() if axis == 0 else a[::-1].copy()
    size = a.shape[1 - axis]
    det = cv2.SIFT_create(4000)
    k1, d1 = det.detectAndCompute(a, None)
    k2, d2 = det.detectAndCompute(m, None)
    r = []
    for p in cv2.BFMatcher(cv2.NORM_L2).knnMatch(d1, d2, k=2):
        if len(p) == 2 and p[0].distance < 0.9 * p[1].distance:
            u, v = k1[p[0].queryIdx].pt, list(k2[p[0].trainIdx].pt)
            v[axis] = size - 1 - v[axis]
            if np.hypot(v[0] - u[0], v[1] - u[1]) < 1.5:
                r.append(v[axis] - u[axis])
    return len(r), float(np.median(r)) if r else float('nan')


def leave_one_out(epirect, x, test, w, h):
    """Sorted held-out norms of `rectify` on the matches x, each left out in turn."""
    out = []
    with tempfile.TemporaryDirectory() as tmp:
        f = os.path.join(tmp, 'm.txt')
        for i in range(len(x)):
            np.savetxt(f, np.delete(x, i, 0), fmt='%.3f')
            p = subprocess.run([epirect, 'rectify', '--matches', f, '--size', '%dx%d' % (w, h), '--seed', '1',
                                '--json', '-'], capture_output=True, text=True, timeout=600)
            try:
                js = json.loads(p.stdout)
                out.append((score.rect_figures(js['H_left'], js['H_right'], test, w, h)['norm'], i))
            except (ValueError, KeyError):
                out.append((float('inf'), i))
    return sorted(out)


def report_loo(epirect, path, x, test, w, h):
    res = leave_one_out(epirect, x, test, w, h)
    v = np.array([r for r, _ in res])
    fin = v[np.isfinite(v)]
    print('%s: %d matches; leaving one out: norm min %.3f p10 %.3f median %.3f p90 %.3f max %.3f (of the '
          'rectified; %d refused); lowest without %s'
          % (path, len(x), fin[0], np.percentile(v, 10), np.median(v), np.percentile(v, 90), fin[-1],
             len(v) - len(fin), ' '.join('%.1f' % c for c in x[res[0][1]])))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--pairs', default=os.path.join(HERE, '..', 'eval', 'pairs'))
    ap.add_argument('--epirect', default='build/tools/epirect')
    ap.add_argument('--loo', nargs='+', metavar='FILE', help='match files to leave out one match at a time')
    args = ap.parse_args()
    d = os.path.join(args.pairs, 'books')
    if args.loo:
        with open(os.path.join(d, 'meta.json')) as f:
            meta = json.load(f)
        test = score.load_matches(os.path.join(d, 'test.txt'))
        for path in args.loo:
            if path == 'sift':
                x = sift_matches(*(cv2.imread(os.path.join(d, f), cv2.IMREAD_GRAYSCALE)
                                   for f in ('left.png', 'right.png')))
                x = x[[np.min(np.max(np.abs(np.array(test) - r), 1)) > 0.5 for r in x]]
            else:
                x = load(path)
            report_loo(args.epirect, path, x, test, meta['width'], meta['height'])
        return 0
    a = cv2.imread(os.path.join(d, 'left.png'), cv2.IMREAD_GRAYSCALE)
    b = cv2.imread(os.path.join(d, 'right.png'), cv2.IMREAD_GRAYSCALE)
    det = cv2.SIFT_create()
    ka = np.array([k.pt for k in det.detect(a, None)])
    kb = np.array([k.pt for k in det.detect(b, None)])
    test = load(os.path.join(d, 'test.txt'))
    print('OpenCV %s' % cv2.__version__)
    for name in ('fit', 'test'):
        t = load(os.path.join(d, name + '.txt'))
        dl, dr = nearest(t[:, :2], ka), nearest(t[:, 2:], kb)
        print('%s.txt: %d matches; nearest SIFT keypoint, median px: left %.4f right %.4f; within 0.01 px: '
              'left %d right %d' % (name, len(t), np.median(dl), np.median(dr), (dl < 0.01).sum(), (dr < 0.01).sum()))
    fit = load(os.path.join(d, 'fit.txt'))
    df = np.array([np.min(np.max(np.abs(fit - r), 1)) for r in test])
    print('test.txt matches also in fit.txt (within 0.5 px): %d' % (df <= 0.5).sum())
    s = sift_matches(a, b)
    dt = np.array([np.min(np.max(np.abs(s - r), 1)) for r in test])
    ds = np.array([np.min(np.max(np.abs(test - r), 1)) for r in s])
    print('test.txt matches in SIFT(4000)\'s %d matches: %d within 0.05 px, %d within 0.5 px; SIFT matches within '
          '0.5 px of a test.txt match: %d' % (len(s), (dt < 0.05).sum(), (dt <= 0.5).sum(), (ds <= 0.5).sum()))
    for axis, name in ((0, 'x'), (1, 'y')):
        n, med = mirror_offset(a, axis)
        print('SIFT mirrored in %s: %d matches, median (mirrored back - original) %.3f px: offset %+.3f px'
              % (name, n, med, -med / 2))
    return 0


if __name__ == '__main__':
    sys.exit(main())
