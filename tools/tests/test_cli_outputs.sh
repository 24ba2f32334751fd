#!/bin/sh
# Outputs that survive every failure (issue 13, findings 3-5):
#   test_cli_outputs.sh EPIRECT
# - a failed second run (its --json unwritable) leaves the earlier
#   rectify -o DIR and warp OUT exactly as they were;
# - a full stdout (/dev/full) is a non-zero exit with a message, for every
#   command that writes to stdout;
# - --json to a symlink, a character device or a FIFO is written through
#   (the link, device or FIFO stays), a regular file is replaced atomically.
set -u
EPI=$1
CLI_LIB_NAME=epirect-outputs
. "$(dirname "$0")/cli_lib.sh"

run 0 "$EPI" synth -o "$T/s" --size 160x120 --seed 3 --count 120 || exit 1
S=$T/s
# Devices are reached through links in $T only: a binary without the fix
# renames over the link, never over /dev/full or /dev/null themselves.
ln -s /dev/full "$T/full" && ln -s /dev/null "$T/null" || exit 1

# ---- finding 3: earlier results kept
run 0 "$EPI" rectify "$S/left.png" "$S/right.png" --matches "$S/matches.txt" -o "$T/d" || exit 1
( cd "$T/d" && md5sum left.png right.png check.png check_input.png ) > "$T/d.sums"
ls -a "$T/d" > "$T/d.list"
run 1 "$EPI" rectify "$S/left.png" "$S/right.png" --matches "$S/matches.txt" -o "$T/d" --focal 90 \
    --json "$T/full" && err_mentions full &&
( cd "$T/d" && md5sum -c --quiet "$T/d.sums" ) && ls -a "$T/d" | cmp -s - "$T/d.list" &&
    ok "rectify -o DIR: a failed --json leaves DIR as it was"
mkdir "$T/ro" && echo keep > "$T/ro/r.json"
run 0 "$EPI" warp "$S/left.png" -H 1,0,0,0,1,0,0,0,1 -o "$T/w.png" || exit 1
md5sum "$T/w.png" > "$T/w.sum"
run 1 "$EPI" warp "$S/left.png" -H 1,0,2,0,1,0,0,0,1 -o "$T/w.png" --json "$T/full" &&
    md5sum -c --quiet "$T/w.sum" && ok "warp: a failed --json leaves OUT as it was"
[ -z "$(ls -A "$T" | grep epirect-)" ] || fail "hidden files left: $(ls -A "$T")"
# a JSON whose directory is missing: refused before anything is placed
run 1 "$EPI" warp "$S/left.png" -H 1,0,2,0,1,0,0,0,1 -o "$T/w.png" --json "$T/nodir/x.json" &&
    md5sum -c --quiet "$T/w.sum" && ok "warp: an uncreatable --json leaves OUT as it was"

# ---- finding 4: stdout on /dev/full
for c in "fundamental --matches $S/matches.txt" "rectify --matches $S/matches.txt --size 160x120 --json -" \
         "warp $S/left.png -H 1,0,0,0,1,0,0,0,1 -o $T/w2.png --json -" "selftest" \
         "bench --size 32x24 --iterations 1" "--version" "--help" "warp --help"; do
    # shellcheck disable=SC2086
    "$EPI" $c >/dev/full 2>"$T/err"
    rc=$?
    if [ "$rc" -eq 0 ]; then fail "exit 0 with stdout on /dev/full: $c"
    elif ! grep -q 'write failed' "$T/err"; then fail "no message for a full stdout: $c: $(cat "$T/err")"
    else ok "full stdout -> exit $rc: $c"; fi
done
[ ! -e "$T/w2.png" ] || fail "warp --json - on a full stdout left its OUT"

# ---- finding 5: special targets written through
echo old > "$T/target.json"
ln -s target.json "$T/link.json"
run 0 "$EPI" warp "$S/left.png" -H 1,0,0,0,1,0,0,0,1 -o "$T/w.png" --json "$T/link.json" &&
    [ -L "$T/link.json" ] && grep -q '"H"' "$T/target.json" && ok "--json to a symlink: written through, link kept" ||
    fail "--json to a symlink: link replaced or target not written"
"$EPI" warp "$S/left.png" -H 1,0,0,0,1,0,0,0,1 -o "$T/w.png" --json /proc/self/fd/1 >"$T/out" 2>"$T/err" &&
    grep -q '"H"' "$T/out" && ok "--json /proc/self/fd/1 (a symlink to stdout) reaches stdout" ||
    fail "--json /proc/self/fd/1: $(cat "$T/err")"
"$EPI" warp "$S/left.png" -H 1,0,0,0,1,0,0,0,1 -o "$T/w.png" --json /proc/self/fd/1 2>"$T/err" | cat >"$T/out" &&
    grep -q '"H"' "$T/out" && ok "--json /proc/self/fd/1 through a pipe" || fail "--json to a pipe: $(cat "$T/err")"
run 0 "$EPI" warp "$S/left.png" -H 1,0,0,0,1,0,0,0,1 -o "$T/w.png" --json "$T/null" && [ -L "$T/null" ] &&
    ok "--json to a link to /dev/null: written through"
# a character device itself (mknod needs root: skipped otherwise)
if mknod "$T/cnull" c 1 3 2>/dev/null; then
    run 0 "$EPI" warp "$S/left.png" -H 1,0,0,0,1,0,0,0,1 -o "$T/w.png" --json "$T/cnull" && [ -c "$T/cnull" ] &&
        ok "--json to a character device: written through, device kept" || fail "--json to a character device"
fi
if mkfifo "$T/fifo" 2>/dev/null; then
    cat "$T/fifo" >"$T/fifo.out" &
    reader=$!
    run 0 "$EPI" warp "$S/left.png" -H 1,0,0,0,1,0,0,0,1 -o "$T/w.png" --json "$T/fifo"
    [ -p "$T/fifo" ] || kill "$reader" 2>/dev/null   # replaced: nobody will write to the reader
    wait "$reader"
    [ -p "$T/fifo" ] && grep -q '"H"' "$T/fifo.out" && ok "--json to a FIFO: written through, FIFO kept" ||
        fail "--json to a FIFO"
fi
mkdir "$T/isdir.json"
run 1 "$EPI" warp "$S/left.png" -H 1,0,0,0,1,0,0,0,1 -o "$T/w.png" --json "$T/isdir.json" &&
    err_mentions 'is a directory' && ok "--json to a directory refused"
echo old > "$T/reg.json"
ln "$T/reg.json" "$T/reg2.json"
run 0 "$EPI" warp "$S/left.png" -H 1,0,0,0,1,0,0,0,1 -o "$T/w.png" --json "$T/reg.json" &&
    grep -q '"H"' "$T/reg.json" && grep -q old "$T/reg2.json" && ok "--json to a regular file: replaced by rename" ||
    fail "--json to a regular file: not replaced by rename"

# ---- finding 6: clear one-line errors, limits said
run 1 "$EPI" warp "$T" -H 1,0,0,0,1,0,0,0,1 -o "$T/x.png" && err_mentions 'is a directory' &&
    ok "a directory as the input image: said so"
run 1 "$EPI" fundamental --matches "$T" && err_mentions 'is a directory' && ok "a directory as the match file: said so"
{ head -20 "$S/matches.txt"; echo "1e308 2 3 4"; sed -n 21,60p "$S/matches.txt"; } >"$T/big.txt"
run 1 "$EPI" fundamental --matches "$T/big.txt" && err_mentions 'big.txt:21: coordinate 1e+308 is out of range' &&
    ok "a finite 1e308 among good matches: its line and what is wrong"
run 1 "$EPI" warp "$S/left.png" -H 1,0,0,0,1,0,0,0,1 --size 16384x16384 -o "$T/x.png" &&
    err_mentions 'image limit of 33554432 pixels' && ok "--size 16384x16384: the limit is said"
run 1 "$EPI" warp "$S/left.png" -H 1,0,0,0,1,0,0,0,1 --size 8192x4097 -o "$T/x.png" &&
    err_mentions 'image limit' && ok "warp output 8192x4097 (one row above 2^25 pixels) refused"
run 0 "$EPI" warp "$S/left.png" -H 1,0,0,0,1,0,0,0,1 --size 8192x4096 -o "$T/x.png" &&
    ok "warp output 8192x4096 (2^25 pixels, the largest) written"
rm -f "$T/x.png"
awk 'BEGIN { for (i = 0; i < 200001; i++) printf "%d %d %d %d\n", i % 640, (i * 7) % 480, (i * 3) % 640, (i * 11) % 480 }' >"$T/many.txt"
"$EPI" fundamental --matches "$T/many.txt" --method 8point >/dev/null 2>"$T/err"
err_mentions '200001 matches; robust estimation takes time' && ok "200001 matches: said before starting"

echo
[ "$FAILS" -eq 0 ] && echo "all passed" || echo "$FAILS failed"
[ "$FAILS" -eq 0 ]
