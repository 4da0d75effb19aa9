#!/usr/bin/env bash
# Cold release builds of kcacc under profile variants (docs/building.md): wall and CPU time,
# the release directory's size, the binary's size, and the rebuild after a one-line edit.
# Usage: scripts/measure-build.sh [VARIANT...] with VARIANT one of
#   plain          the release profile as it is
#   debug1         debug = 1
#   lines          debug = "line-tables-only"
#   incremental    incremental = true
# Results are appended to build-times.txt; each variant builds into its own empty target
# directory under ${TMPDIR:-/tmp} (about 1.5 GB each, removed afterwards). Run it on a quiet
# machine: every build uses all cores.
set -euo pipefail
cd "$(dirname "$0")/.."
out=build-times.txt
[ $# -gt 0 ] || set -- plain debug1 incremental
for variant in "$@"; do
    case $variant in
        plain) over=() ;;
        debug1) over=(--config 'profile.release.debug=1') ;;
        lines) over=(--config 'profile.release.debug="line-tables-only"') ;;
        incremental) over=(--config 'profile.release.incremental=true') ;;
        *) echo "unknown variant $variant" >&2; exit 2 ;;
    esac
    dir=$(mktemp -d "${TMPDIR:-/tmp}/kcacc-build-$variant.XXXX")
    echo "== $variant $(git rev-parse --short HEAD) $(date +%FT%T) load $(cut -d' ' -f1-3 /proc/loadavg)" >> "$out"
    CARGO_TARGET_DIR=$dir /usr/bin/time -a -o "$out" \
        -f "$variant cold: %e s wall, %U s user, %S s sys, %M KB max RSS" \
        cargo build --release --locked --bin kcacc "${over[@]}" > "$dir.log" 2>&1
    echo "$variant release dir $(du -sh "$dir/release" | cut -f1), binary $(stat -c %s "$dir/release/kcacc") bytes" >> "$out"
    cp src/text.rs "$dir.text.rs"
    echo "// an edit" >> src/text.rs
    CARGO_TARGET_DIR=$dir /usr/bin/time -a -o "$out" \
        -f "$variant one-line edit rebuild: %e s wall, %U s user, %S s sys" \
        cargo build --release --locked --bin kcacc "${over[@]}" >> "$dir.log" 2>&1 || true
    cp "$dir.text.rs" src/text.rs
    rm -rf "$dir" "$dir.text.rs"
done
cat "$out"
