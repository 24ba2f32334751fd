#!/usr/bin/env python3
"""Scores epirect's fundamental matrix and rectification on held-out matches.

usage: score.py [--epirect PATH] [--pairs DIR] [--only NAME ...] [--seed N]
                [--options "OPTS"] [--fundamental [--seeds N]] [--json FILE]

Plain Python 3, no third-party modules. PAIRS (default: the pairs/ directory
beside this script) holds one directory per pair with fit.txt (matches given
to epirect), test.txt (held-out inlier matches, used only here) and meta.json
(width, height; F_true where known). See tools/eval/README.md.

Rectification (default): for every pair it runs
    epirect rectify --matches fit.txt --size WxH --seed N [OPTS] --json -
and scores the JSON's F, H_left and H_right on test.txt:
  F       RMS Sampson distance of the held-out matches under F (px)
  truth   the same for meta.json's F_true (what a perfect estimate scores)
  rect    RMS vertical disparity y0' - y1' of the held-out matches after
          rectification (px of the rectified images)
  norm    the same with each disparity divided by the local vertical scale
          of the two homographies at the match (px of the original images),
          so shrinking the output cannot hide error
  max     largest |y0' - y1'| (px)
  orth    Mallon-Whelan orthogonality error: angle between the transformed
          horizontal and vertical mid-lines, minus 90 deg, worst image (deg)
  aspect  ratio of the lengths of the transformed diagonals, worst image
          (>= 1; 1 = no change of aspect)

--matches-dir DIR: epirect gets DIR/NAME.txt for pair NAME instead of its
fit.txt (e.g. `epirect match` output); the scoring is unchanged.

--fundamental: runs `epirect fundamental --matches fit.txt --seed S [OPTS]
--json -` for S = 1..SEEDS and prints the held-out RMS Sampson distance of
seed 1, the median and worst over the seeds, how many seeds stay under 1 px,
and the true F's figure.

Exit status 0 when every pair was scored, 1 otherwise.
"""
import argparse
import json
import math
import os
import shlex
import statistics
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))


def load_matches(path):
    """x0 y0 x1 y1 per line (left image first); '#' starts a comment line."""
    with open(path) as f:
        return [tuple(float(v) for v in line.split()[:4])
                for line in f if line.strip() and not line.lstrip().startswith('#')]


def flat9(M):
    """A 3x3 matrix as 9 numbers, row-major (accepts nested or flat lists)."""
    if len(M) == 3:
        return [float(v) for row in M for v in row]
    return [float(v) for v in M]


def sampson_sq(F, m):
    """Squared Sampson distance of match m under F (x1^T F x0 = 0), px^2."""
    x0, y0, x1, y1 = m
    l1 = (F[0] * x0 + F[1] * y0 + F[2], F[3] * x0 + F[4] * y0 + F[5], F[6] * x0 + F[7] * y0 + F[8])
    l0 = (F[0] * x1 + F[3] * y1 + F[6], F[1] * x1 + F[4] * y1 + F[7])
    r = x1 * l1[0] + y1 * l1[1] + l1[2]
    g2 = l1[0] ** 2 + l1[1] ** 2 + l0[0] ** 2 + l0[1] ** 2
    if g2 > 0:
        return r * r / g2
    return 0.0 if r == 0 else math.inf


def sampson_rms(F, matches):
    F = flat9(F)
    return math.sqrt(sum(sampson_sq(F, m) for m in matches) / len(matches))


def project(H, x, y):
    w = H[6] * x + H[7] * y + H[8]
    return (H[0] * x + H[1] * y + H[2]) / w, (H[3] * x + H[4] * y + H[5]) / w


def vertical_scale(H, x, y):
    """Length of d(H(x, y))/dy: rectified px per original px down the image."""
    w = H[6] * x + H[7] * y + H[8]
    u, v = project(H, x, y)
    return math.hypot((H[1] - u * H[7]) / w, (H[4] - v * H[7]) / w)


def distortion(H, width, height):
    """(orthogonality error in degrees, diagonal aspect ratio >= 1) of H over the image."""
    xr, yb = width - 1.0, height - 1.0
    top, right, bottom, left = (project(H, *p) for p in
                                ((xr / 2, 0), (xr, yb / 2), (xr / 2, yb), (0, yb / 2)))
    hx, hy = right[0] - left[0], right[1] - left[1]
    vx, vy = bottom[0] - top[0], bottom[1] - top[1]
    cos = (hx * vx + hy * vy) / (math.hypot(hx, hy) * math.hypot(vx, vy))
    orth = abs(math.degrees(math.acos(max(-1.0, min(1.0, cos)))) - 90.0)
    c00, c10, c11, c01 = (project(H, *p) for p in ((0, 0), (xr, 0), (xr, yb), (0, yb)))
    ratio = math.dist(c00, c11) / math.dist(c10, c01)
    return orth, max(ratio, 1.0 / ratio)


def rect_figures(H0, H1, test, width, height):
    """Figures of the homography pair H0 (left), H1 (right) on the held-out matches."""
    H0, H1 = flat9(H0), flat9(H1)
    dy, dn = [], []
    for x0, y0, x1, y1 in test:
        d = project(H0, x0, y0)[1] - project(H1, x1, y1)[1]
        dy.append(d)
        dn.append(d / (0.5 * (vertical_scale(H0, x0, y0) + vertical_scale(H1, x1, y1))))
    (o0, a0), (o1, a1) = distortion(H0, width, height), distortion(H1, width, height)
    rms = lambda v: math.sqrt(sum(t * t for t in v) / len(v))
    return {'rect': rms(dy), 'norm': rms(dn), 'max': max(abs(t) for t in dy),
            'orth': max(o0, o1), 'aspect': max(a0, a1)}


def pair_names(pairs, only=None):
    names = sorted(n for n in os.listdir(pairs)
                   if all(os.path.exists(os.path.join(pairs, n, f)) for f in ('fit.txt', 'test.txt', 'meta.json')))
    return [n for n in names if n in only] if only else names


def load_pair(pairs, name):
    d = os.path.join(pairs, name)
    with open(os.path.join(d, 'meta.json')) as f:
        meta = json.load(f)
    return d, meta, load_matches(os.path.join(d, 'test.txt'))


def run_json(cmd):
    """(JSON, None) of a successful epirect run, else (None, reason)."""
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    try:
        js = json.loads(p.stdout)
    except ValueError:
        return None, 'exit %d, no JSON: %s' % (p.returncode, (p.stderr or p.stdout).strip()[:80])
    if p.returncode != 0 or js.get('status') != 'ok':
        return None, 'exit %d: %s %s' % (p.returncode, js.get('status'), str(js.get('message', ''))[:60])
    return js, None


def truth_rms(meta, test):
    return sampson_rms(meta['F_true'], test) if 'F_true' in meta else None


def fmt(v, spec):
    return spec % v if v is not None and math.isfinite(v) else '-'.rjust(len(spec % 0.0))


def median_of(rows, key):
    v = [r[key] for r in rows if r.get(key) is not None]
    return statistics.median(v) if v else None


def fit_path(args, d, name):
    """The matches given to epirect: the pair's fit.txt, or --matches-dir's NAME.txt."""
    return os.path.join(args.matches_dir, name + '.txt') if args.matches_dir else os.path.join(d, 'fit.txt')


def score_rectify(args, names):
    print('%-18s | %6s %6s | %6s %6s %6s | %5s %6s' % (
        'pair', 'F', 'truth', 'rect', 'norm', 'max', 'orth', 'aspect'))
    rows = []
    for name in names:
        d, meta, test = load_pair(args.pairs, name)
        cmd = [args.epirect, 'rectify', '--matches', fit_path(args, d, name),
               '--size', '%dx%d' % (meta['width'], meta['height']), '--seed', str(args.seed)]
        js, err = run_json(cmd + shlex.split(args.options) + ['--json', '-'])
        if err:
            print('%-18s | FAILED %s' % (name, err))
            continue
        r = rect_figures(js['H_left'], js['H_right'], test, meta['width'], meta['height'])
        r.update(pair=name, F=sampson_rms(js['F'], test), truth=truth_rms(meta, test))
        rows.append(r)
        print('%-18s | %6.3f %s | %6.3f %6.3f %6.3f | %5.2f %6.3f' % (
            name, r['F'], fmt(r['truth'], '%6.3f'), r['rect'], r['norm'], r['max'], r['orth'], r['aspect']))
    print('\n%d of %d pairs scored' % (len(rows), len(names)))
    for label, sel in (('real', lambda n: not n.startswith('synth_')), ('synthetic', lambda n: n.startswith('synth_'))):
        part = [r for r in rows if sel(r['pair'])]
        if part:
            print('median over %d %s pairs: F %.3f  rect %.3f  norm %.3f  orth %.2f  aspect %.3f; worst norm %.3f, orth %.2f' % (
                len(part), label, median_of(part, 'F'), median_of(part, 'rect'), median_of(part, 'norm'),
                median_of(part, 'orth'), median_of(part, 'aspect'),
                max(r['norm'] for r in part), max(r['orth'] for r in part)))
    if rows:
        print('median over all %d pairs: norm %.3f' % (len(rows), median_of(rows, 'norm')))
    return rows


def score_fundamental(args, names):
    print('held-out RMS Sampson distance (px) of `epirect fundamental`, seeds 1..%d' % args.seeds)
    print('%-18s | %6s %6s %6s %5s | %6s' % ('pair', 'seed 1', 'median', 'worst', '<1px', 'truth'))
    rows = []
    for name in names:
        d, meta, test = load_pair(args.pairs, name)
        errs, fails = [], []
        for s in range(1, args.seeds + 1):
            cmd = [args.epirect, 'fundamental', '--matches', fit_path(args, d, name), '--seed', str(s)]
            js, err = run_json(cmd + shlex.split(args.options) + ['--json', '-'])
            if err:
                fails.append('seed %d: %s' % (s, err))
            errs.append(sampson_rms(js['F'], test) if js else math.inf)
        r = {'pair': name, 'seed1': errs[0], 'median': statistics.median(errs), 'worst': max(errs),
             'under_1px': sum(e < 1.0 for e in errs), 'truth': truth_rms(meta, test), 'failed': len(fails)}
        rows.append(r)
        print('%-18s | %s %s %s %2d/%-2d | %s' % (
            name, fmt(r['seed1'], '%6.3f'), fmt(r['median'], '%6.3f'), fmt(r['worst'], '%6.3f'),
            r['under_1px'], args.seeds, fmt(r['truth'], '%6.3f')))
        for f in fails[:3]:
            print('    epirect failed: %s' % f)
    syn = [r['seed1'] for r in rows if r['pair'].startswith('synth_')]
    if syn:
        print('\nsynthetic pairs, seed 1: median %.3f px, worst %.3f px' % (statistics.median(syn), max(syn)))
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--epirect', default='build/tools/epirect', help='the epirect executable')
    ap.add_argument('--pairs', default=os.path.join(HERE, 'pairs'), help='directory of pairs')
    ap.add_argument('--only', nargs='*', help='pair names to score')
    ap.add_argument('--seed', type=int, default=1, help='rectify --seed (default 1)')
    ap.add_argument('--options', default='', metavar='OPTS',
                    help='extra epirect options, e.g. --options=--no-shear or --options "--cost vertical" '
                         '(a single option needs the = form)')
    ap.add_argument('--matches-dir', metavar='DIR',
                    help='give epirect DIR/NAME.txt instead of each pair\'s fit.txt (e.g. matches '
                         'made by `epirect match` from the images); test.txt still scores')
    ap.add_argument('--fundamental', action='store_true', help='score `epirect fundamental` instead')
    ap.add_argument('--seeds', type=int, default=20, help='with --fundamental: seeds 1..N (default 20)')
    ap.add_argument('--json', metavar='FILE', help='also write the figures as JSON')
    args = ap.parse_args()
    if not os.access(args.epirect, os.X_OK):
        print('score.py: %s is not an executable (build it: meson setup build -Dtool=enabled '
              '&& ninja -C build)' % args.epirect, file=sys.stderr)
        return 1
    names = pair_names(args.pairs, args.only)
    if not names:
        print('score.py: no pairs in %s' % args.pairs, file=sys.stderr)
        return 1
    rows = score_fundamental(args, names) if args.fundamental else score_rectify(args, names)
    if args.json:
        with open(args.json, 'w') as f:
            json.dump(rows, f, indent=1)
            f.write('\n')
    complete = len(rows) == len(names) and not any(r.get('failed') for r in rows)
    return 0 if complete else 1


if __name__ == '__main__':
    sys.exit(main())
