#!/usr/bin/env bash
# Firmware figures for the Cortex-M4 static library of a cross build:
#   tools/fw_report.sh [BUILD_DIR]      (default: build-m4)
# where BUILD_DIR was made with
#   meson setup BUILD_DIR --cross-file tools/cross/cortex-m4.ini && ninja -C BUILD_DIR
#
# 1. .text size (arm-none-eabi-size).
# 2. Fails (exit 1) if the library references heap, stdio or process-control
#    symbols (arm-none-eabi-nm -u): the core must run without them.
# 3. Stack: the largest single frame (-fstack-usage .su files) and the worst
#    call chain through the core (-fcallgraph-info=su .ci files, set in the
#    cross file). Callees outside the library (libgcc's soft-double helpers,
#    libm) and callbacks called through pointers are not in those files and
#    count as 0 bytes; the self-test's
#    measured high-water mark on qemu (printed by `meson test -v`) covers them.
set -euo pipefail

build=${1:-build-m4}
lib=$build/libepirect.a
objdir=$build/libepirect.a.p
if [ ! -f "$lib" ]; then
    echo "fw_report: $lib not found; build it with:" >&2
    echo "  meson setup $build --cross-file tools/cross/cortex-m4.ini && ninja -C $build" >&2
    exit 1
fi
if ! arm-none-eabi-readelf -h "$lib" 2>/dev/null | grep "Machine:.*ARM" >/dev/null; then
    echo "fw_report: $lib is not an ARM library (not a cross build?)" >&2
    exit 1
fi

status=0

echo "== code size: arm-none-eabi-size -t $lib"
arm-none-eabi-size -t "$lib"
text_berkeley=$(arm-none-eabi-size -t "$lib" | awk '/\(TOTALS\)/ {print $1}')
text_code=$(arm-none-eabi-size -A "$lib" | awk '$1 ~ /^\.text/ {s += $2} END {print s + 0}')
echo "fw_report: .text ${text_code} bytes of code; ${text_berkeley} bytes with read-only data (size's text column)"

echo
echo "== undefined symbols: arm-none-eabi-nm -u $lib"
# References between the library's own objects are not dependencies.
defined=$(arm-none-eabi-nm --defined-only "$lib" | awk 'NF == 3 {print $3}' | sort -u)
undef=$(arm-none-eabi-nm -u "$lib" | awk '$1 == "U" {print $2}' | sort -u | comm -23 - <(echo "$defined"))
echo "external references: $(echo "$undef" | tr '\n' ' ')"
heap_re='^_?(malloc|calloc|realloc|reallocf|free|memalign|aligned_alloc|posix_memalign|valloc|pvalloc)(_r)?$'
stdio_re='^_?_?(v?[fs]?n?i?printf|v?[fs]?i?scanf|puts|fputs|putchar|fputc|putc|getchar|fgetc|getc|fgets|gets|fopen|freopen|fclose|fflush|fread|fwrite|fseek|ftell|rewind|perror|setvbuf|setbuf|ungetc|tmpfile|remove|rename|_impure_ptr|stdin|stdout|stderr)(_r|_chk)?$'
proc_re='^_?(abort|exit|_exit|atexit|rand|srand|random|srandom|raise|signal)(_r)?$'
for kind in heap stdio proc; do
    case $kind in
        heap) re=$heap_re; what="heap (malloc family)" ;;
        stdio) re=$stdio_re; what="stdio" ;;
        proc) re=$proc_re; what="abort/exit/rand" ;;
    esac
    bad=$(echo "$undef" | grep -E "$re" || true)
    if [ -n "$bad" ]; then
        echo "fw_report: FAIL: $what symbols referenced: $(echo "$bad" | tr '\n' ' ')"
        # Name the objects that reference them.
        for s in $bad; do
            arm-none-eabi-nm -A -u "$lib" | awk -v s="$s" '$NF == s {print "  " $0}'
        done
        status=1
    else
        echo "fw_report: ok: no $what symbols"
    fi
done

echo
echo "== stack: .su and .ci files in $objdir"
shopt -s nullglob
su_files=("$objdir"/*.su)
ci_files=("$objdir"/*.ci)
if [ ${#su_files[@]} -eq 0 ]; then
    echo "fw_report: FAIL: no .su files in $objdir (cross build without -fstack-usage?)"
    exit 1
fi
# 4. Stack budget: every public function's worst chain against its line in
#    tools/stack_budget.txt (or $STACK_BUDGET); fails when one is over or
#    missing. STACK_BUDGET_WRITE=FILE writes a fresh budget there instead.
budget=${STACK_BUDGET:-$(dirname "${BASH_SOURCE[0]}")/stack_budget.txt}
export STACK_BUDGET=$budget STACK_BUDGET_WRITE=${STACK_BUDGET_WRITE:-}
python3 - "${#su_files[@]}" "${su_files[@]}" "${ci_files[@]}" <<'PY' || status=1
import re, sys

n_su = int(sys.argv[1])
su_files = sys.argv[2:2 + n_su]
ci_files = sys.argv[2 + n_su:]

# .su lines: "file:line:col:function<TAB>bytes<TAB>static|dynamic|bounded"
frames = []
for path in su_files:
    for line in open(path):
        parts = line.rstrip("\n").split("\t")
        if len(parts) != 3:
            continue
        loc, size, kind = parts
        frames.append((int(size), kind, loc.rsplit(":", 1)[-1], loc.rsplit(":", 1)[0]))
frames.sort(key=lambda f: -f[0])
print("largest frames (bytes, kind, function, location):")
for size, kind, func, loc in frames[:8]:
    print(f"  {size:6d}  {kind:8s} {func}  ({loc})")
unbounded = [f for f in frames if f[1] != "static"]
if unbounded:
    print("functions with non-static frames (alloca/VLA?):")
    for size, kind, func, loc in unbounded:
        print(f"  {size:6d}  {kind:8s} {func}  ({loc})")
worst = frames[0]
print(f"fw_report: largest frame {worst[0]} bytes in {worst[2]}")

if not ci_files:
    print("fw_report: no .ci files (cross file without -fcallgraph-info=su): call chains not computed")
    sys.exit(0)

# .ci (VCG): nodes carry "N bytes (kind)" in their label when defined here;
# edges are calls. Nodes are keyed by function name: the library has one
# definition per external name, and static names are kept per file.
node_re = re.compile(r'node: \{ title: "([^"]*)" label: "([^"]*)"')
edge_re = re.compile(r'edge: \{ sourcename: "([^"]*)" targetname: "([^"]*)"')
size_re = re.compile(r'\\n(\d+) bytes \((\w+)\)')
own = {}       # title -> bytes
kinds = {}
edges = {}
ext_name = {}  # bare function name -> title of its definition (non-static)
for path in ci_files:
    text = open(path).read()
    for title, label in node_re.findall(text):
        m = size_re.search(label)
        if m:
            own[title] = int(m.group(1))
            kinds[title] = m.group(2)
    for src, dst in edge_re.findall(text):
        edges.setdefault(src, set()).add(dst)
for title in own:
    ext_name.setdefault(title.rsplit(":", 1)[-1], title)

def resolve(t):
    if t in own:
        return t
    return ext_name.get(t.rsplit(":", 1)[-1])  # call into another object of the library

memo, on_path = {}, set()
recursive = set()
def chain(t):
    """Worst stack bytes of t and its deepest path (library functions only)."""
    if t in memo:
        return memo[t]
    if t in on_path:
        recursive.add(t)
        return (0, [])
    on_path.add(t)
    best = (0, [])
    for d in edges.get(t, ()):
        r = resolve(d)
        if r is not None:
            c = chain(r)
            if c[0] > best[0]:
                best = c
    on_path.discard(t)
    memo[t] = (own[t] + best[0], [t] + best[1])
    return memo[t]

public = [t for t in own if t.rsplit(":", 1)[-1].startswith("epr_")]
ranked = sorted(((chain(t), t) for t in public), key=lambda x: -x[0][0])
print("worst call chains from public functions (bytes, chain; libgcc/libm callees count 0):")
for (total, path), t in ranked[:8]:
    print(f"  {total:6d}  " + " -> ".join(p.rsplit(":", 1)[-1] for p in path))
indirect = sorted(src.rsplit(":", 1)[-1] for src, dsts in edges.items() if "__indirect_call" in dsts)
if indirect:
    print("fw_report: indirect calls (caller's callbacks, not counted): " + ", ".join(indirect))
if recursive:
    print("fw_report: recursion (chain figures are a lower bound): "
          + ", ".join(sorted(r.rsplit(":", 1)[-1] for r in recursive)))
# The per-frame path of firmware that only warps (plan once, push rows).
remap = [(c, t) for c, t in ranked if t.rsplit(":", 1)[-1].startswith("epr_remap_")]
if remap:
    (total, path), t = remap[0]
    print(f"fw_report: remap worst stack {total} bytes, from {t.rsplit(':', 1)[-1]} (" +
          " -> ".join(p.rsplit(":", 1)[-1] for p in path) + ")")
# The features stream's entry points (firmware: init once per frame, push rows, finish).
for (total, path), t in ranked:
    if t.rsplit(":", 1)[-1].startswith("epr_features_stream_"):
        print(f"fw_report: features stream stack {total} bytes, from {t.rsplit(':', 1)[-1]} (" +
              " -> ".join(p.rsplit(":", 1)[-1] for p in path) + ")")
if ranked:
    (total, path), t = ranked[0]
    print(f"fw_report: worst stack {total} bytes, from {t.rsplit(':', 1)[-1]}")

import os
worst = {t.rsplit(":", 1)[-1]: c[0] for c, t in ranked}
out = os.environ.get("STACK_BUDGET_WRITE")
if out:
    # Budget = measured chain + 25% (at least 256 B), rounded up to 64 B: room
    # for libgcc/libm frames (counted 0 here) and ordinary change.
    with open(out, "w") as f:
        f.write("# Cortex-M4 stack budget per public entry point, bytes (tools/fw_report.sh checks it).\n"
                "# Budget = worst call chain from -fstack-usage/-fcallgraph-info (release -O3,\n"
                "# libgcc/libm callees and callbacks count 0) + 25% (at least 256 B), rounded up\n"
                "# to 64 B. Regenerate: STACK_BUDGET_WRITE=tools/stack_budget.txt bash tools/fw_report.sh DIR\n"
                "# function  budget  (measured)\n")
        for name in sorted(worst):
            b = worst[name] + max(worst[name] // 4, 256)
            f.write(f"{name} {(b + 63) // 64 * 64}  # {worst[name]}\n")
    print(f"fw_report: stack budget written to {out}")
    sys.exit(0)
path = os.environ.get("STACK_BUDGET", "")
if not os.path.exists(path):
    print(f"fw_report: FAIL: no stack budget file {path}")
    sys.exit(1)
budget = {}
for line in open(path):
    line = line.split("#", 1)[0].split()
    if len(line) >= 2:
        budget[line[0]] = int(line[1])
over = [(n, w, budget[n]) for n, w in sorted(worst.items()) if n in budget and w > budget[n]]
missing = sorted(n for n in worst if n not in budget)
for n, w, b in over:
    print(f"fw_report: FAIL: {n} needs {w} bytes of stack, budget {b} ({path})")
for n in missing:
    print(f"fw_report: FAIL: {n} has no stack budget in {path}")
tight = sorted(worst, key=lambda n: -worst[n] / budget.get(n, 1))[:3]
print(f"fw_report: stack budget: {len(worst) - len(over) - len(missing)} of {len(worst)} entry points "
      "within budget; closest: " + ", ".join(f"{n} {worst[n]}/{budget.get(n, 0)}" for n in tight))
sys.exit(1 if over or missing else 0)
PY
exit $status
