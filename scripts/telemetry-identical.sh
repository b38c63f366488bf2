#!/usr/bin/env bash
# Byte-identity check of a change that must not alter behaviour.
#
#   scripts/telemetry-identical.sh REV [OUT_DIR]
#
# Builds git revision REV and the working tree in release, runs the same mission files (those of
# the working tree) with both binaries, and compares byte for byte:
#   - `serpens run` of every mission in missions/ (the teleoperated door run under its scripted
#     operator) and of every mission in tests/missions/ (most of those fail or abort on purpose):
#     telemetry.jsonl, report.html, the summary JSON, stdout, stderr and the exit code;
#   - `serpens check` of every mission file above: stdout, stderr and the exit code;
#   - `serpens test missions tests/missions`: stdout, stderr and the exit code.
# Output folders are named the same on both sides (the binary is the only difference), so the
# paths printed are the same. Exits 0 when everything is identical, 1 otherwise with the list.
#
# The revision is exported with `git archive` (no worktree is added) and built into this
# checkout's target/ (the registry dependencies are shared; only the crate itself is rebuilt);
# its binary is kept there under telemetry-identical/ by commit.
# The Dynamixel backend is not covered: its runs are paced by the wall clock.
set -euo pipefail

rev=${1:?usage: scripts/telemetry-identical.sh REV [OUT_DIR]}
root=$(git rev-parse --show-toplevel)
out=${2:-${TMPDIR:-/tmp}/serpens-identical-$$}
target=${CARGO_TARGET_DIR:-$root/target}
cd "$root"

sha=$(git rev-parse --verify "$rev^{commit}")
cache="$target/telemetry-identical"
rm -rf "$out"
mkdir -p "$out/bin" "$cache"
# The revision's binary is kept in target/ by commit, so a re-run only builds the working tree.
if [ ! -x "$cache/serpens-$sha" ]; then
    rm -rf "$cache/src-$sha"
    mkdir -p "$cache/src-$sha"
    git archive "$sha" | tar -x -C "$cache/src-$sha"
    echo "building $rev ($sha) in release" >&2
    (cd "$cache/src-$sha" && CARGO_TARGET_DIR=$target cargo build --release --quiet --bin serpens)
    cp "$target/release/serpens" "$cache/serpens-$sha"
fi
cp "$cache/serpens-$sha" "$out/bin/base"
echo "building the working tree in release" >&2
CARGO_TARGET_DIR=$target cargo build --release --quiet --bin serpens
cp "$target/release/serpens" "$out/bin/work"

# name | serpens arguments (run from the working tree's root; OUT is this case's output folder)
cases=()
for m in missions/*.yaml missions/*.rhai tests/missions/*.yaml tests/missions/*.rhai \
    tests/missions/fields/*.yaml tests/missions/fields/*.rhai; do
    [ -e "$m" ] || continue
    name=$(echo "$m" | tr '/' '_')
    if [ "$m" = missions/door_pass_teleop.yaml ]; then
        cases+=("run_$name|run $m --operator missions/operator/door_pass_teleop.yaml")
    else
        cases+=("run_$name|run $m")
    fi
    cases+=("check_$name|check $m")
done
cases+=("test_all|test missions tests/missions")

run_side() {
    local side=$1 name=$2 args=$3
    local dir="$out/$side/$name"
    mkdir -p "$dir"
    local case_out="$out/case/$name"
    rm -rf "$case_out"
    mkdir -p "$case_out"
    local extra=()
    case $args in run\ *) extra=(--out "$case_out" --summary-json "$case_out/summary.json") ;; esac
    # shellcheck disable=SC2086
    set +e
    "$out/bin/$side" $args "${extra[@]}" >"$dir/stdout" 2>"$dir/stderr"
    echo $? >"$dir/exit_code"
    set -e
    # Move the run's files to this side's folder; the next side writes to the same path.
    for f in telemetry.jsonl report.html summary.json; do
        [ -e "$case_out/$f" ] && mv "$case_out/$f" "$dir/$f"
    done
    return 0
}

differ=()
n=0
for c in "${cases[@]}"; do
    name=${c%%|*}
    args=${c#*|}
    run_side base "$name" "$args"
    run_side work "$name" "$args"
    n=$((n + 1))
    for f in "$out/base/$name"/*; do
        f=$(basename "$f")
        if ! cmp -s "$out/base/$name/$f" "$out/work/$name/$f"; then
            differ+=("$name/$f")
        fi
    done
    for f in "$out/work/$name"/*; do
        f=$(basename "$f")
        [ -e "$out/base/$name/$f" ] || differ+=("$name/$f (only in the working tree)")
    done
done

lines=$(cat "$out"/base/run_*/telemetry.jsonl 2>/dev/null | wc -l || true)
echo "$n cases, $lines telemetry lines compared; outputs in $out/{base,work}"
if [ ${#differ[@]} -eq 0 ]; then
    echo "identical"
    exit 0
fi
echo "DIFFERENT:"
printf '  %s\n' "${differ[@]}"
exit 1
