#!/usr/bin/python3
"""Rectification from pixels: epirect's matcher beside OpenCV's SIFT and ORB,
each fed to the same rectifier and scored the same way, plus the matcher's
speed against ORB's, in one run.

usage: compare_match.py [--epirect PATH] [--pairs DIR] [--iterations K]
                        [--only NAME ...] [--baseline PATH] [--keep-test]

Pairs: books and rig_dev from PAIRS (default tools/eval/pairs: images,
test.txt, meta.json), and synth640, made here by `epirect synth --size
640x480 --seed 1 --count 600 --outliers 0.1 --noise 0.5` and split by
tools/eval/split_synth.py (its test.txt: 300 noise-free true matches).
Only the images are used to make matches; test.txt only scores.

Matchers (each writes a match file, x0 y0 x1 y1 per line):
  epirect  `epirect match LEFT RIGHT -o FILE` (its defaults)
  sift     cv2.SIFT_create(4000), BFMatcher(NORM_L2) knnMatch k=2, ratio 0.8
  orb      cv2.ORB_create(1000), BFMatcher(NORM_HAMMING) knnMatch k=2, ratio 0.8
Each file goes to `epirect rectify --matches FILE --size WxH --json -`; the
result is scored with tools/eval/score.py's rect_figures on test.txt, also
when rectify warns (status not_converged: the homographies are returned and
the score shows whether they are usable). A refusal (non-zero exit, e.g.
planar, epipole_in_image) is printed as such: no rectification returned.
Held out for real: a match of a file that is also a test.txt match (all
four coordinates within LEAK_PX = 0.5 px) is dropped before rectify (and
counted in the `dropped` column): books' fit.txt and test.txt are OpenCV
SIFT keypoints, and 20 of books' 30 test.txt matches are also in SIFT(4000)'s
own match list; scored with them, SIFT is scored on its own input
(--keep-test: keep them, the figures before this check).
Columns: matches in the file (after that drop), dropped, rectify's inliers, held-out RMS Sampson
distance of rectify's F (px), norm = normalised vertical disparity (px, the
README's figure), max = largest |dy| (px), status.

Speed (decoding excluded on both sides), in two settings, each side with
the same threads: the pair is decoded once as 8-bit gray; ORB detect +
compute on both images + BFMatcher knnMatch + ratio test is timed
  serial    with one OpenCV thread (cv2.setNumThreads(1)) against
            `epirect bench --match LEFT RIGHT --threads 1`;
  threads   with OpenCV's default threads (cv2.setNumThreads(-1), the count
            cv2.getNumThreads() then gives is printed) against epirect's
            default threads (no --threads: the online cores, at most 4;
            `bench --match` prints the count);
bench gives epirect's median_ms (decoded images, the whole matcher:
detection, descriptor matches, up to five robust-F + guided attempts,
stopping at the first clean one), each run a fresh process (its first
touches of memory and its thread starts included), while ORB runs in this
one (warm after its first round). Both run on the same cores: with other
load on the machine the threads setting is the one that suffers.
Ratio = epirect / ORB of the same setting. The machine may be shared:
compare ratios, not ms. The K timing rounds interleave everything (round
i: ORB serial, each binary serial, ORB threads, each binary threads; one
`bench --match --iterations 1` run each), so that a load change on a shared
machine hits all alike; --baseline BIN times a second epirect binary (e.g.
a build of an older commit) in the same rounds and prints its ratios too
(a binary without --threads, older than it, is single-threaded: the same
run in both settings, marked "serial only").

Benchmark helper only, not a build or test dependency: needs Debian's
python3-opencv (and numpy), runs with /usr/bin/python3; exit 2 without it.
  /usr/bin/python3 tools/bench/compare_match.py --epirect build/tools/epirect
"""
import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.dont_write_bytecode = True  # no __pycache__ left in the source tree
sys.path.insert(0, os.path.join(HERE, '..', 'eval'))
import score  # noqa: E402  (tools/eval/score.py: matches, figures)

try:
    import cv2
    import numpy as np
except ImportError as e:
    print('compare_match.py: %s. This benchmark needs OpenCV for Python (Debian: '
          'apt-get install python3-opencv) and runs with /usr/bin/python3.' % e, file=sys.stderr)
    sys.exit(2)

SYNTH = ['--size', '640x480', '--seed', '1', '--count', '600', '--outliers', '0.1', '--noise', '0.5']


def make_synth(epirect, tmp):
    """synth640: an `epirect synth` pair split like the evaluation pairs."""
    s, d = os.path.join(tmp, 'synth_raw'), os.path.join(tmp, 'synth640')
    subprocess.run([epirect, 'synth', '-o', s] + SYNTH, check=True, capture_output=True)
    os.makedirs(d)
    subprocess.run([sys.executable, os.path.join(HERE, '..', 'eval', 'split_synth.py'), s, d,
                    'epirect synth ' + ' '.join(SYNTH), '0', '0'], check=True, capture_output=True)
    for f in ('left.png', 'right.png'):
        shutil.copy(os.path.join(s, f), os.path.join(d, f))
    return d


def cv_matches(kind, a, b):
    """(x0, y0, x1, y1) rows of OpenCV's SIFT or ORB matches, ratio test 0.8."""
    if kind == 'sift':
        det, norm = cv2.SIFT_create(4000), cv2.NORM_L2
    else:
        det, norm = cv2.ORB_create(1000), cv2.NORM_HAMMING
    ka, da = det.detectAndCompute(a, None)
    kb, db = det.detectAndCompute(b, None)
    rows = []
    if da is None or db is None:
        return rows
    for p in cv2.BFMatcher(norm).knnMatch(da, db, k=2):
        if len(p) == 2 and p[0].distance < 0.8 * p[1].distance:
            rows.append(ka[p[0].queryIdx].pt + kb[p[0].trainIdx].pt)
    return rows


def write_rows(path, rows):
    with open(path, 'w') as f:
        for r in rows:
            f.write('%.3f %.3f %.3f %.3f\n' % tuple(r))


LEAK_PX = 0.5


def drop_test_matches(path, test):
    """Drop from the match file path the matches that are test.txt matches
    (every coordinate within LEAK_PX); returns how many."""
    rows = score.load_matches(path)
    kept = [r for r in rows if not any(max(abs(a - b) for a, b in zip(r, t)) <= LEAK_PX for t in test)]
    write_rows(path, kept)
    return len(rows) - len(kept)


def rectify_score(epirect, path, meta, test):
    """Figures of `epirect rectify --matches path` on test.txt (a dict)."""
    n = len(score.load_matches(path))
    p = subprocess.run([epirect, 'rectify', '--matches', path, '--size',
                        '%dx%d' % (meta['width'], meta['height']), '--json', '-'],
                       capture_output=True, text=True, timeout=600)
    try:
        js = json.loads(p.stdout)
    except ValueError:
        js = {'status': 'exit %d' % p.returncode}
    out = {'matches': n, 'status': js.get('status'), 'exit': p.returncode}
    if p.returncode == 0 and 'H_left' in js:
        r = score.rect_figures(js['H_left'], js['H_right'], test, meta['width'], meta['height'])
        out.update(inliers=js.get('inliers'), F=score.sampson_rms(js['F'], test), norm=r['norm'],
                   max=r['max'])
    return out


def orb_once(a, b):
    """ms of one ORB(1000) detect + compute on both images + matching."""
    t0 = time.perf_counter()
    cv_matches('orb', a, b)
    return 1000.0 * (time.perf_counter() - t0)


def has_threads(epirect):
    """Whether the binary's bench takes --threads (older ones are single-threaded)."""
    p = subprocess.run([epirect, 'bench', '--help'], capture_output=True, text=True, timeout=60)
    return '--threads' in p.stdout


def epirect_ms(epirect, left, right, k, threads):
    """epirect's (median ms of k runs, threads used), or (None, None) when the
    matcher refuses the pair. threads: a count, 0 for the default, None for
    a binary without the option."""
    opt = [] if not threads else ['--threads', str(threads)]
    p = subprocess.run([epirect, 'bench', '--size', '64x48', '--iterations', str(k), '--match',
                        left, right] + opt, capture_output=True, text=True, timeout=3600)
    try:
        js = json.loads(p.stdout)['match']
        return js['median_ms'], js.get('threads', 1)
    except (ValueError, KeyError):
        return None, None


def timings(bins, left, right, a, b, k):
    """Medians over k interleaved rounds, per setting (serial, threads): ORB's
    ms and its thread count, then per binary (ms or None: refused, threads)."""
    out = {}
    runs = {s: ([], [[] for _ in bins], [None for _ in bins]) for s in ('serial', 'threads')}
    thr = [has_threads(e) for e in bins]
    for _ in range(k):
        for setting in ('serial', 'threads'):
            orb, eps, used = runs[setting]
            cv2.setNumThreads(1 if setting == 'serial' else -1)
            orb.append(orb_once(a, b))
            for i, e in enumerate(bins):
                if setting == 'threads' and not thr[i]:
                    continue   # serial only: its serial runs stand for both
                ms, used[i] = epirect_ms(e, left, right, 1, (1 if setting == 'serial' else 0) if thr[i] else None)
                eps[i].append(ms)
    for setting in ('serial', 'threads'):
        orb, eps, used = runs[setting]
        cv2.setNumThreads(1 if setting == 'serial' else -1)
        med = [None if None in t or not t else statistics.median(t) for t in eps]
        out[setting] = (statistics.median(orb), cv2.getNumThreads(), med, used)
    cv2.setNumThreads(1)
    return out, thr


def fmt(v, spec):
    return spec % v if isinstance(v, (int, float)) else '-'


def one_pair(args, name, d, tmp):
    with open(os.path.join(d, 'meta.json')) as f:
        meta = json.load(f)
    test = score.load_matches(os.path.join(d, 'test.txt'))
    left, right = os.path.join(d, 'left.png'), os.path.join(d, 'right.png')
    a, b = cv2.imread(left, cv2.IMREAD_GRAYSCALE), cv2.imread(right, cv2.IMREAD_GRAYSCALE)
    rows = []
    for kind in ('epirect', 'sift', 'orb'):
        path = os.path.join(tmp, '%s.%s.txt' % (name, kind))
        if kind == 'epirect':
            p = subprocess.run([args.epirect, 'match', left, right, '-o', path, '--json', '-'],
                               capture_output=True, text=True, timeout=600)
            if p.returncode != 0:
                try:
                    st = json.loads(p.stdout).get('status')
                except ValueError:
                    st = '?'
                rows.append((kind, {'matches': 0, 'status': 'match refused: exit %d, %s' % (p.returncode, st)}))
                continue
        else:
            write_rows(path, cv_matches(kind, a, b))
        dropped = 0 if args.keep_test else drop_test_matches(path, test)
        rows.append((kind, dict(rectify_score(args.epirect, path, meta, test), dropped=dropped)))
    for kind, r in rows:
        print('%-10s %-8s | %7s %7s %7s | %7s %7s %7s | %s' % (
            name, kind, r['matches'], fmt(r.get('dropped'), '%d'), fmt(r.get('inliers'), '%d'),
            fmt(r.get('F'), '%.3f'), fmt(r.get('norm'), '%.3f'), fmt(r.get('max'), '%.3f'), r['status']))
    bins = [args.epirect] + ([args.baseline] if args.baseline else [])
    return name, timings(bins, left, right, a, b, args.iterations)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--epirect', default='build/tools/epirect')
    ap.add_argument('--pairs', default=os.path.join(HERE, '..', 'eval', 'pairs'))
    ap.add_argument('--iterations', type=int, default=5, help='timing runs per side (median)')
    ap.add_argument('--only', nargs='*', help='pair names (books rig_dev synth640)')
    ap.add_argument('--baseline', help='a second epirect binary timed in the same rounds')
    ap.add_argument('--keep-test', action='store_true',
                    help='keep the matches that are test.txt matches (scored on their own input)')
    args = ap.parse_args()
    for e in [args.epirect] + ([args.baseline] if args.baseline else []):
        if not os.access(e, os.X_OK):
            print('compare_match.py: %s is not an executable' % e, file=sys.stderr)
            return 1
    tmp = tempfile.mkdtemp(prefix='compare_match.')
    try:
        pairs = [('books', os.path.join(args.pairs, 'books')), ('rig_dev', os.path.join(args.pairs, 'rig_dev'))]
        pairs.append(('synth640', make_synth(args.epirect, tmp)))
        pairs = [p for p in pairs if not args.only or p[0] in args.only]
        print('OpenCV %s; held-out scores of `epirect rectify --matches` on each matcher\'s file' % cv2.__version__)
        print('%-10s %-8s | %7s %7s %7s | %7s %7s %7s | %s' % ('pair', 'matcher', 'matches', 'dropped', 'inliers',
                                                             'F', 'norm', 'max', 'status'))
        times = [one_pair(args, name, d, tmp) for name, d in pairs]
        print('\nmatching time, decoding excluded, median of %d interleaved rounds (ms): epirect bench '
              '--match vs ORB(1000)+BFMatcher, each setting with the same threads on both sides' % args.iterations)
        print('%-10s %-8s %-8s | %7s %7s | %7s %7s | %s' % ('pair', 'binary', 'setting', 'threads', 'ms',
                                                        'orb thr', 'orb ms', 'ratio binary/orb'))
        for name, (t, thr) in times:
            for setting in ('serial', 'threads'):
                ms_o, n_o, med, used = t[setting]
                for i, label in enumerate(['epirect', 'baseline'][:len(med)]):
                    src = t['serial'] if setting == 'threads' and not thr[i] else t[setting]
                    v, n = src[2][i], src[3][i]
                    note = '' if thr[i] else '  (serial only: no --threads)'
                    if v is None:
                        print('%-10s %-8s %-8s | %7s %7s | %7d %7.1f | refused' % (name, label, setting, '-', '-', n_o, ms_o))
                    else:
                        print('%-10s %-8s %-8s | %7d %7.1f | %7d %7.1f | %6.2f%s' % (
                            name, label, setting, n or 1, v, n_o, ms_o, v / ms_o, note))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
