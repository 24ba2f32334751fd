#!/usr/bin/env python3
"""Turns one `epirect synth` output into an evaluation pair (used by make-synth.sh).

usage: split_synth.py SYNTH_DIR PAIR_DIR COMMAND ROTATION FORWARD

SYNTH_DIR holds synth's matches.txt (noisy, with outliers) and truth.json
(F, the outlier indices, the noise-free matches). The matches are split in
their order: every outlier and the first inliers until N_FIT rows go to
fit.txt, copied as synth wrote them; the next N_TEST inliers go to test.txt,
noise-free. Deterministic: the same inputs give the same files.
"""
import json
import os
import sys

N_FIT = 300
N_TEST = 300


def match_rows(path):
    with open(path) as f:
        return [line.rstrip('\n') for line in f if line.strip() and not line.startswith('#')]


def main():
    src, dst, command, rotation, forward = sys.argv[1:6]
    rows = match_rows(os.path.join(src, 'matches.txt'))
    with open(os.path.join(src, 'truth.json')) as f:
        truth = json.load(f)
    outliers = set(truth['outliers'])
    true_rows = truth['true_matches']
    if len(rows) != len(true_rows):
        sys.exit('split_synth: %d matches but %d true matches' % (len(rows), len(true_rows)))
    n_in_fit = N_FIT - len(outliers)
    fit, test, inliers_seen = [], [], 0
    for i, row in enumerate(rows):
        if i in outliers:
            fit.append(row)
        elif inliers_seen < n_in_fit:
            fit.append(row)
            inliers_seen += 1
        elif len(test) < N_TEST:
            test.append(' '.join('%.4f' % v for v in true_rows[i]))
    if len(fit) != N_FIT or len(test) != N_TEST:
        sys.exit('split_synth: %d fit / %d test rows, want %d / %d' % (len(fit), len(test), N_FIT, N_TEST))
    F = truth['F']
    meta = {
        'kind': 'synthetic (epirect synth)',
        'generator': command,
        'rotation_deg': float(rotation),
        'forward': float(forward),
        'noise_px': truth['noise_px'],
        'width': truth['width'],
        'height': truth['height'],
        'F_true': [F[0:3], F[3:6], F[6:9]],
        'n_fit': len(fit),
        'outliers_in_fit': len(outliers),
        'n_test': len(test),
        'test_noise_free': True,
    }
    for name, lines in (('fit.txt', fit), ('test.txt', test)):
        with open(os.path.join(dst, name), 'w') as f:
            f.write('\n'.join(lines) + '\n')
    with open(os.path.join(dst, 'meta.json'), 'w') as f:
        json.dump(meta, f, indent=1)
        f.write('\n')


if __name__ == '__main__':
    main()
