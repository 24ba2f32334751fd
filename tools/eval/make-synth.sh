#!/usr/bin/env bash
# Generates the synthetic evaluation pairs with `epirect synth` (fixed seeds,
# so the same files every run) in the layout of the real pairs:
#   OUTDIR/synth_rRR_fF_sS/fit.txt    300 matches for the estimator: 240 inliers
#                                     with 0.5 px Gaussian noise + 60 outliers (20%)
#   OUTDIR/synth_rRR_fF_sS/test.txt   300 other inliers, noise-free (never given
#                                     to the estimator; scoring only)
#   OUTDIR/synth_rRR_fF_sS/meta.json  width, height, F_true, how it was made
# RR = rotation between the cameras (deg, --rotation), F = forward part of the
# baseline direction (--direction 1,0,F; 0 = synth's default, mostly sideways),
# S = seed. 800x600 images, focal 720 px.
#   bash tools/eval/make-synth.sh build/tools/epirect tools/eval/pairs
# The committed tools/eval/pairs/synth_* are this script's output; to check
# that they still are (e.g. after a change to synth):
#   bash tools/eval/make-synth.sh build/tools/epirect /tmp/synth &&
#       for d in /tmp/synth/*/; do diff -r "$d" "tools/eval/pairs/$(basename "$d")"; done
set -euo pipefail
exe=$1 out=$2
here=$(cd "$(dirname "$0")" && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# rotation (deg), forward part of the baseline, seed: one pair per line
while read -r rot fwd seed; do
    name=$(printf 'synth_r%02d_f%.1f_s%d' "$rot" "$fwd" "$seed")
    dir=()
    [ "$fwd" = 0 ] || dir=(--direction "1,0,$fwd")
    rm -rf "$tmp/s"
    if ! "$exe" synth -o "$tmp/s" --seed "$seed" --rotation "$rot" "${dir[@]}" --size 800x600 \
            --count 600 --outliers 0.1 --noise 0.5 >/dev/null 2>"$tmp/err"; then
        cat "$tmp/err" >&2
        exit 1
    fi
    mkdir -p "$out/$name"
    python3 "$here/split_synth.py" "$tmp/s" "$out/$name" \
        "epirect synth --seed $seed --rotation $rot ${dir[*]} --size 800x600 --count 600 --outliers 0.1 --noise 0.5" \
        "$rot" "$fwd"
done <<'PAIRS'
5 0 1
5 0 2
15 0 1
15 0 2
25 0 1
25 0 2
35 0 1
35 0 2
45 0 1
45 0 2
15 0.3 1
15 0.3 2
30 0.3 1
30 0.3 2
PAIRS
echo "make-synth: $(find "$out" -maxdepth 1 -name 'synth_*' | wc -l) synthetic pairs in $out"
