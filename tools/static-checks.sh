#!/usr/bin/env bash
# cppcheck and clang-tidy on src/ and tools/, both must be clean:
#   bash tools/static-checks.sh BUILD_DIR
# BUILD_DIR: any host build (its compile_commands.json), e.g. the fuzz build
# of .ci/run. Checks: .clang-tidy (each family justified there) and
# tools/cppcheck-suppressions.txt (each suppression justified there).
set -euo pipefail
src=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=$(cd "$1" && pwd)
cd "$src"
status=0
mapfile -t files < <(ls src/*.c src/*/*.c tools/*.c)

echo "== cppcheck $(cppcheck --version | awk '{print $2}') on src/ tools/ (${#files[@]} files)"
if cppcheck -q --std=c99 --enable=warning,portability,performance --inline-suppr \
        --suppressions-list=tools/cppcheck-suppressions.txt --error-exitcode=1 \
        -Iinclude -Isrc -Itools -j2 "${files[@]}"; then
    echo "static-checks: cppcheck clean"
else
    echo "static-checks: cppcheck FAILED"
    status=1
fi

tidy=$(command -v clang-tidy || command -v clang-tidy-14)
echo "== $tidy on src/ tools/ (checks: .clang-tidy)"
if printf '%s\n' "${files[@]}" | xargs -P 2 -n 4 "$tidy" -p "$build" --quiet 2>/dev/null; then
    echo "static-checks: clang-tidy clean"
else
    echo "static-checks: clang-tidy FAILED"
    status=1
fi
exit $status
