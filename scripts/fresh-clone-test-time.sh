#!/usr/bin/env bash
# How long `cargo test` takes on a fresh clone of one revision: build, run, and a rebuild after
# touching src/lib.rs (what an edit of the crate costs before the tests run again).
#
#   scripts/fresh-clone-test-time.sh REV [DIR]
#
# Clones this repository at REV into DIR (default: a new folder under $TMPDIR) with its own
# target/ (dependencies are built from the local registry cache; nothing is downloaded if it is
# warm), then prints `build_s`, `run_s` (the test run after the build, every test binary),
# `rebuild_s` and `test_binaries`. The run's exit code is printed beside each figure; the
# outputs are kept in DIR/build.out, DIR/test.out. Measure on an otherwise idle machine, one
# revision after the other.
set -uo pipefail

rev=${1:?usage: scripts/fresh-clone-test-time.sh REV [DIR]}
root=$(git rev-parse --show-toplevel)
dir=${2:-$(mktemp -d "${TMPDIR:-/tmp}/serpens-fresh-XXXXXX")}
rm -rf "$dir"
git clone --quiet "$root" "$dir"
cd "$dir"
git checkout --quiet "$rev"
export CARGO_TARGET_DIR="$dir/target"

seconds() { # command... : prints the wall time (s) and the exit code
    local start end rc
    start=$(date +%s.%N)
    "$@"
    rc=$?
    end=$(date +%s.%N)
    printf '%.1f rc %d\n' "$(echo "$end - $start" | bc)" "$rc"
}

echo "rev $(git rev-parse HEAD)"
echo "build_s $(seconds sh -c 'cargo test --no-run >build.out 2>&1')"
echo "run_s $(seconds sh -c 'cargo test >test.out 2>&1')"
touch src/lib.rs
echo "rebuild_s $(seconds sh -c 'cargo test --no-run >/dev/null 2>&1')"
echo "test_binaries $(grep -c '^     Running ' test.out)"
