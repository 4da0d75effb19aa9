#!/usr/bin/env bash
# Fuzz the parser, checker and plan writer (fuzz/README.md) on a stable toolchain, without
# cargo-fuzz: build fuzz/ with libFuzzer's coverage instrumentation (the flags cargo-fuzz
# passes, less the address sanitizer, which needs nightly) and run it for SECONDS.
# Usage: scripts/fuzz.sh [SECONDS]   (default 600). Crashes land in fuzz/artifacts/.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-600}
target=$(rustc -vV | sed -n 's/^host: //p')
export CARGO_TARGET_DIR=${CARGO_TARGET_DIR:-target/fuzz}
# --target keeps the instrumentation off build scripts and proc macros.
RUSTFLAGS="-Cpasses=sancov-module -Cllvm-args=-sanitizer-coverage-level=4 \
-Cllvm-args=-sanitizer-coverage-inline-8bit-counters -Cllvm-args=-sanitizer-coverage-pc-table \
-Cllvm-args=-sanitizer-coverage-trace-compares --cfg fuzzing -Cdebug-assertions -Coverflow-checks" \
    cargo build --release --manifest-path fuzz/Cargo.toml --target "$target" --bin check
bin=$(realpath "$CARGO_TARGET_DIR/$target/release/check")
mkdir -p fuzz/corpus/check fuzz/artifacts
cp -n curricula/*.kcac tests/diagnostics/*.kcac fuzz/corpus/check/ 2>/dev/null || true
cd fuzz
exec "$bin" corpus/check -max_total_time="$seconds" \
    -rss_limit_mb=4096 -print_final_stats=1 -artifact_prefix=artifacts/
