#!/usr/bin/env python3
"""`epirect match` on several `epirect synth` scenes, scored like
compare_match.py's synth640 (split by tools/eval/split_synth.py, the matches
fed to `epirect rectify --matches`, held-out figures of score.py), one
column per binary, so two builds compare scene by scene.

usage: match_scenes.py BIN [BIN ...] [--set default|more|chessboards] [--scenes FILE]

BIN may carry `epirect match` options after it in the same argument,
e.g. 'build/tools/epirect --coarse 0'.

A scene is one line of synth options (without -o): --set picks one of
SETS below (default: seeds, rotations, forward motion, chessboards 1-4 and
make-synth.sh's scenes; more: other seeds, rotations, sizes and
chessboards 5-8; chessboards: seeds 9-22), --scenes FILE takes one per
line. Printed last, per binary: how many rectify, and on the scenes all
rectify the median and mean held-out norm and F RMS.
Columns per binary: the pass that gave the matches (c: coarse, f: full),
the held-out RMS Sampson distance of match's own F (px), matches written,
held-out norm of rectify's result (px), status.
No OpenCV needed.
  python3 tools/bench/match_scenes.py /tmp/epirect-main build/tools/epirect
"""
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
sys.dont_write_bytecode = True
sys.path.insert(0, os.path.join(HERE, '..', 'eval'))
import score  # noqa: E402

BASE = '--size 640x480 --count 600 --outliers 0.1 --noise 0.5'
SCENES = ['--seed %d %s' % (s, BASE) for s in range(1, 9)] + [
    '--seed %d --rotation %d %s' % (s, r, BASE) for s, r in ((1, 15), (2, 30), (3, 45))] + [
    '--seed %d --rotation 15 --direction 1,0,0.3 %s' % (s, BASE) for s in (1, 2)] + [
    '--seed %d --direction 0,0,1 %s' % (s, BASE) for s in (1, 2)] + [
    '--seed %d --size 800x600 --count 600 --outliers 0.1 --noise 0.5' % s for s in (1, 2)] + [
    '--seed %d --target chessboard %s' % (s, BASE) for s in (1, 2, 3, 4)] + [
    # tools/eval/make-synth.sh's scenes (800x600, focal 720)
    '--seed %d --rotation %d%s --size 800x600 --count 600 --outliers 0.1 --noise 0.5'
    % (s, r, ' --direction 1,0,0.3' if f else '', ) for r, f in ((5, 0), (15, 0), (15, 1), (25, 0), (30, 1), (35, 0),
                                                              (45, 0)) for s in (1, 2)]
MORE = ['--seed %d %s' % (s, BASE) for s in range(9, 17)] + [
    sc for s in (3, 4, 5, 6) for sc in ('--seed %d --rotation 20 %s' % (s, BASE),
                                        '--seed %d --rotation 10 --direction 1,0,0.2 --size 800x600 --count 600 '
                                        '--outliers 0.1 --noise 0.5' % s)] + [
    '--seed %d --target chessboard %s' % (s, BASE) for s in (5, 6, 7, 8)] + [
    '--seed %d --size 1280x720 --count 600 --outliers 0.1 --noise 0.5' % s for s in (3, 4)]
SETS = {'default': SCENES, 'more': MORE,
        'chessboards': ['--seed %d --target chessboard %s' % (s, BASE) for s in range(9, 23)]}


def scene_pair(epirect, opts, tmp, i):
    s, d = os.path.join(tmp, 'raw%d' % i), os.path.join(tmp, 'pair%d' % i)
    subprocess.run([epirect, 'synth', '-o', s] + opts.split(), check=True, capture_output=True)
    os.makedirs(d)
    subprocess.run([sys.executable, os.path.join(HERE, '..', 'eval', 'split_synth.py'), s, d,
                    'epirect synth ' + opts, '0', '0'], check=True, capture_output=True)
    return s, d


def run(binopts, s, d, tmp):
    epirect, extra = binopts.split()[0], binopts.split()[1:]
    with open(os.path.join(d, 'meta.json')) as f:
        meta = json.load(f)
    test = score.load_matches(os.path.join(d, 'test.txt'))
    path = os.path.join(tmp, 'm.txt')
    p = subprocess.run([epirect, 'match', os.path.join(s, 'left.png'), os.path.join(s, 'right.png'),
                        '-o', path, '--json', '-'] + extra, capture_output=True, text=True, timeout=600)
    try:
        mj = json.loads(p.stdout)
    except ValueError:
        mj = {}
    frms = score.sampson_rms(mj['F'], test) if 'F' in mj else float('nan')
    tag = '%s %6.3f' % (mj.get('pass', '?')[0], frms)
    if p.returncode != 0:
        try:
            return '%5s %7s %-10s' % ('-', '-', json.loads(p.stdout).get('status')), None
        except ValueError:
            return 'exit %d' % p.returncode, None
    p = subprocess.run([epirect, 'rectify', '--matches', path, '--size', '%dx%d' % (meta['width'], meta['height']),
                        '--json', '-'], capture_output=True, text=True, timeout=600)
    n = len(score.load_matches(path))
    try:
        js = json.loads(p.stdout)
    except ValueError:
        return '%5d %7s exit %d' % (n, '-', p.returncode), None
    if p.returncode != 0 or 'H_left' not in js:
        return '%5d %7s %-10s' % (n, '-', js.get('status')), None
    r = score.rect_figures(js['H_left'], js['H_right'], test, meta['width'], meta['height'])
    return '%s %5d %7.3f %-10s' % (tag, n, r['norm'], js.get('status')), (r['norm'], frms)


def main():
    args = sys.argv[1:]
    scenes = SCENES
    if '--set' in args:
        k = args.index('--set')
        scenes = SETS[args[k + 1]]
        del args[k:k + 2]
    if '--scenes' in args:
        k = args.index('--scenes')
        with open(args[k + 1]) as f:
            scenes = [ln.strip() for ln in f if ln.strip() and not ln.startswith('#')]
        del args[k:k + 2]
    if not args or args[0] in ('-h', '--help'):
        print(__doc__, file=sys.stderr)
        return 0 if args else 1
    tmp = tempfile.mkdtemp(prefix='match_scenes.')
    try:
        norms = [[] for _ in args]
        for i, opts in enumerate(scenes):
            s, d = scene_pair(args[0].split()[0], opts, tmp, i)
            cols = [run(b, s, d, tmp) for b in args]
            for k, c in enumerate(cols):
                norms[k].append(c[1])
            print('%-62s | %s' % (opts.replace(BASE, '').strip(), ' | '.join(c[0] for c in cols)), flush=True)
        both = [i for i in range(len(scenes)) if all(n[i] is not None for n in norms)]
        for b, n in zip(args, norms):
            v, f = [n[i][0] for i in both], [n[i][1] for i in both]
            print('%-40s rectified %2d of %d; on the %d all rectify: norm median %.3f mean %.3f, '
                  'F rms median %.3f mean %.3f' % (b, sum(x is not None for x in n), len(n), len(v),
                                                    statistics.median(v), statistics.mean(v),
                                                    statistics.median(f), statistics.mean(f)))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
