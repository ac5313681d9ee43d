#!/usr/bin/env bash
# Coverage-guided fuzzing (cargo-fuzz, libFuzzer) of the four parsers of user input, each for a bounded time:
# the targets in fuzz/fuzz_targets/, started from the seeds in fuzz/seeds/<target>/ and growing a corpus in a
# temporary directory (never in the repository). Fails if any target crashes (a panic, a timeout, or the memory
# limit); prints the number of inputs each target ran.
#
#   FUZZ_SECONDS   seconds per target (default 60)
#   FUZZ_TIMEOUT   seconds one input may take before it counts as a failure (default 10)
#   FUZZ_TOOLCHAIN rustup toolchain (default stable)
#
# Toolchain: stable. With `--sanitizer none` cargo-fuzz passes only stable `-C` flags (the sancov coverage
# passes) and libfuzzer-sys builds libFuzzer with the system C++ compiler, so no nightly is needed; the address
# sanitizer (cargo-fuzz's default) would need nightly's `-Zsanitizer`. Checked with cargo-fuzz 0.13.2 and
# rustc 1.95.0 stable.
#
# A crash leaves its input in fuzz/artifacts/<target>/ (git-ignored); cargo-fuzz prints the commands to
# reproduce and minimise it (`cargo +stable fuzz run --sanitizer none <target> <file>`,
# `cargo +stable fuzz tmin --sanitizer none <target> <file>`).
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TERM_COLOR=never
export RUST_BACKTRACE=1

seconds=${FUZZ_SECONDS:-60}
timeout=${FUZZ_TIMEOUT:-10}
toolchain=${FUZZ_TOOLCHAIN:-stable}
targets=(profile_text shape_parameters scene_text obj_import)

if ! cargo "+$toolchain" fuzz --version >/dev/null 2>&1; then
    echo "cargo-fuzz is missing: installing it"
    cargo install cargo-fuzz --locked
fi
cargo "+$toolchain" fuzz --version
cargo "+$toolchain" --version

# The fuzz crate is its own workspace, so the main `cargo fmt --all -- --check` does not see it.
(cd fuzz && cargo "+$toolchain" fmt --all -- --check)

# Release build (cargo-fuzz's default), no sanitizer. `cargo fuzz` has no --locked: check the lock by hand.
cargo "+$toolchain" fuzz build --sanitizer none
if ! git diff --quiet -- fuzz/Cargo.lock; then
    echo "fuzz/Cargo.lock changed during the build: commit the updated lock" >&2
    git --no-pager diff --stat -- fuzz/Cargo.lock >&2
    exit 1
fi

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
stamp="$work/stamp"
touch "$stamp"

failed=()
declare -A runs
for t in "${targets[@]}"; do
    printf '\n--- %s: %s s (%s)\n' "$t" "$seconds" "$(date +%T)"
    mkdir -p "$work/corpus/$t"
    log="$work/$t.log"
    # The first corpus directory receives the new inputs; the seed directory is only read.
    if cargo "+$toolchain" fuzz run --sanitizer none "$t" "$work/corpus/$t" "fuzz/seeds/$t" -- \
        -max_total_time="$seconds" -timeout="$timeout" -rss_limit_mb=2048 -max_len=4096 \
        -print_final_stats=1 >"$log" 2>&1; then
        status=ok
    else
        status=FAILED
        failed+=("$t")
        echo "$t failed; the end of its log:"
        tail -n 150 "$log"
    fi
    runs[$t]=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n 1)
    grep -E '^(Done|stat::)' "$log" || true
    echo "$t: $status, ${runs[$t]:-?} inputs, corpus $(find "$work/corpus/$t" -type f | wc -l) files"
done

echo
echo "inputs run per target:"
total=0
for t in "${targets[@]}"; do
    printf '  %-17s %12s\n' "$t" "${runs[$t]:-?}"
    total=$((total + ${runs[$t]:-0}))
done
printf '  %-17s %12s\n' total "$total"

if ((${#failed[@]})); then
    echo
    echo "fuzzing failed: ${failed[*]}" >&2
    while IFS= read -r -d '' f; do
        echo "$f (hex):" >&2
        od -An -tx1 -v "$f" | tr -d ' \n' | fold -w 96 >&2
        echo >&2
    done < <(find fuzz/artifacts -type f -newer "$stamp" -print0 2>/dev/null)
    exit 1
fi
echo "fuzzing passed"
