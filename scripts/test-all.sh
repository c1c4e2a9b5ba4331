#!/usr/bin/env bash
# railmon's one test command: formatting, lints (host and firmware target),
# the firmware's builds (QEMU and the STM32F4 board), then every test,
# including the firmware under QEMU (needs qemu-system-arm; `.ci/run`
# installs it), then the firmware's cost report and budget check.
# Ends with one line `N passed, M failed` totalled over all test binaries.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

TARGET=thumbv7em-none-eabihf

step() { printf '\n==> %s\n' "$*"; }

step "cargo fmt --all --check"
cargo fmt --all --check

step "cargo clippy --workspace --all-targets -- -D warnings"
cargo clippy --workspace --all-targets -- -D warnings

step "cargo clippy -p railmon-core -p railmon-firmware --target $TARGET -- -D warnings"
cargo clippy -p railmon-core -p railmon-firmware --target "$TARGET" -- -D warnings

# The QEMU binaries, in the firmware profile and the target dir the tests
# and the cost report use (so neither builds them again).
step "cargo build -p railmon-firmware --profile firmware --target $TARGET --bins"
CARGO_TARGET_DIR=target/qemu-test cargo build -p railmon-firmware --profile firmware --target "$TARGET" --bins

# The STM32F4 board on its own: built with the firmware library's default
# `qemu` feature off, so it cannot share an invocation with the QEMU build.
step "cargo clippy -p railmon-board-stm32f4 --target $TARGET -- -D warnings"
cargo clippy -p railmon-board-stm32f4 --target "$TARGET" -- -D warnings

step "cargo build -p railmon-board-stm32f4 --profile firmware --target $TARGET"
cargo build -p railmon-board-stm32f4 --profile firmware --target "$TARGET"

step "cargo test --workspace --no-fail-fast"
log="$(mktemp "${TMPDIR:-/tmp}/railmon-test.XXXXXX")"
trap 'rm -f "$log"' EXIT
status=0
cargo test --workspace --no-fail-fast 2>&1 | tee "$log" || status=$?

# Lines like: test result: ok. 12 passed; 0 failed; 0 ignored; ...
read -r passed failed < <(
    sed -n 's/^test result: [A-Za-z]*\. \([0-9]*\) passed; \([0-9]*\) failed;.*/\1 \2/p' "$log" |
        awk '{ p += $1; f += $2 } END { print p + 0, f + 0 }'
)
# The firmware's cost against its budgets (instructions per sample, flash,
# RAM): a measurement, not a test, but over budget fails the run.
cost_status=0
if [ "$status" -eq 0 ]; then
    step "cargo firmware-cost"
    cargo firmware-cost || cost_status=$?
fi

echo
echo "${passed} passed, ${failed} failed"
if [ "$status" -ne 0 ] || [ "$failed" -ne 0 ] || [ "$cost_status" -ne 0 ]; then
    exit 1
fi
