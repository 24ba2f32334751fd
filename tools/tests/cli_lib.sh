# Shared by the CLI test scripts (sourced): a scratch directory $T removed
# on exit, failure counting, and the run/err_mentions checks.
#   CLI_LIB_NAME=epirect-cli . "$(dirname "$0")/cli_lib.sh"
T=$(mktemp -d "${TMPDIR:-/tmp}/${CLI_LIB_NAME:-epirect-test}.XXXXXX") || exit 1
trap 'rm -rf "$T"' EXIT
FAILS=0

fail() { echo "FAIL: $*"; FAILS=$((FAILS + 1)); }
ok() { echo "ok: $*"; }

# run EXPECTED_EXIT cmd... : stdout -> $T/out, stderr -> $T/err
run() {
    run_want=$1; shift
    "$@" >"$T/out" 2>"$T/err"
    run_got=$?
    if [ "$run_got" -ne "$run_want" ]; then
        fail "exit $run_got (wanted $run_want): $*"; sed 's/^/  stderr: /' "$T/err" | head -5
        return 1
    fi
    return 0
}

# A failing command must say something on one line naming the file.
err_mentions() {
    if ! grep -qF -- "$1" "$T/err"; then
        fail "stderr does not mention '$1': $(head -c 300 "$T/err")"
        return 1
    fi
    return 0
}
