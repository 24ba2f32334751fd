#!/usr/bin/env bash
# Before/after check for refactors: runs one epirect binary over a set of
# evaluation pairs and writes everything it prints (JSON of fundamental and
# rectify under several options and seeds, checksums of rectified/warped
# images) into OUTDIR, one file per run. Two snapshots of the same pairs
# from two builds must be identical: diff -r them.
#   bash tools/eval/snapshot.sh EPIRECT PAIRS_DIR OUTDIR
#   bash tools/eval/snapshot.sh /tmp/epirect-old tools/eval/pairs /tmp/old
#   bash tools/eval/snapshot.sh build/tools/epirect tools/eval/pairs /tmp/new
#   diff -r /tmp/old /tmp/new && echo same
# compare-snapshots.sh does both snapshots and the diff in one command.
# The pairs directory and temporary paths in messages are written as PAIRS
# and TMP, so the spelling of PAIRS_DIR does not matter.
# A pair is a directory with fit.txt and meta.json (width, height) and, for
# real pairs, left.png and right.png.
set -uo pipefail
exe=$1 pairs=$2 out=$3
mkdir -p "$out"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

size_of() {  # size_of META: WxH from meta.json
    python3 -c 'import json,sys; m=json.load(open(sys.argv[1])); print("%dx%d" % (m["width"], m["height"]))' "$1"
}

# shellcheck disable=SC2154  # name is set by each caller: name=... run ARGS
run() {  # run NAME ARGS...: stdout, stderr and the exit status into OUTDIR/NAME
    "$exe" "$@" >"$out/$name.out" 2>"$out/$name.err"
    echo "exit $?" >>"$out/$name.out"
}

for dir in "$pairs"/*/; do
    p=$(basename "$dir")
    [ -f "$dir/fit.txt" ] || continue
    size=$(size_of "$dir/meta.json")
    for seed in 1 2; do
        for m in ransac 8point 7point; do
            name="$p.fundamental.$m.s$seed" run fundamental --matches "$dir/fit.txt" --method "$m" --seed "$seed" --json -
        done
        name="$p.fundamental.norefine.s$seed" run fundamental --matches "$dir/fit.txt" --no-refine --seed "$seed"
        name="$p.rectify.s$seed" run rectify --matches "$dir/fit.txt" --size "$size" --seed "$seed" --json -
    done
    for opt in "--cost vertical" "--no-shear" "--start zero" "--full" "--free none" "--free f1,cy1" \
               "--no-balance" "--refit 1" "--focal 500"; do
        tag=$(echo "$opt" | tr -c 'a-z0-9\n' '_')
        # shellcheck disable=SC2086
        name="$p.rectify$tag" run rectify --matches "$dir/fit.txt" --size "$size" $opt --json -
    done
    if [ -f "$dir/left.png" ]; then
        rm -rf "$tmp/o"
        name="$p.rectify_images" run rectify "$dir/left.png" "$dir/right.png" --matches "$dir/fit.txt" \
            -o "$tmp/o" --json -
        (cd "$tmp/o" 2>/dev/null && md5sum ./*.png) >"$out/$p.rectify_images.md5"
        name="$p.warp" run warp "$dir/left.png" -H 0.97,0.05,12.5,-0.04,1.01,-7.25,1e-5,-2e-5,1 \
            -o "$tmp/w.png" --json -
        md5sum <"$tmp/w.png" >"$out/$p.warp.md5"
        name="$p.rotate" run rotate "$dir/right.png" --focal 600 --roll 3 --pitch -2 --yaw 1.5 \
            -o "$tmp/r.png" --json -
        md5sum <"$tmp/r.png" >"$out/$p.rotate.md5"
    fi
done
# Output paths in messages differ between runs, and the pairs directory
# between spellings of it; keep only what the binary decides.
sed -i -e "s|$tmp|TMP|g" -e "s|$pairs|PAIRS|g" "$out"/*
echo "snapshot: $(find "$out" -maxdepth 1 -type f | wc -l) files in $out"
