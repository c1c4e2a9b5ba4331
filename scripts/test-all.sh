#!/usr/bin/env bash
# railmon's one test command: formatting, lints (host and firmware target),
# the API docs (broken links fail),
# the firmware's builds (QEMU and the STM32F4 board), then every test,
# including the firmware under QEMU, then the firmware's cost report and
# budget check. First installs what a fresh machine lacks (the thumb target,
# qemu-system-arm: root or sudo for the system package).
# Ends with one line `N passed, M failed` totalled over all test binaries.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
# Nothing here reads stdin; cargo's probe `rustc -` would read an inherited
# one that is not empty (a job's pipe) as source and fail.
exec </dev/null

TARGET=thumbv7em-none-eabihf

step() { printf '\n==> %s\n' "$*"; }

# Set-up, idempotent: what the tests need beyond rustup's stable toolchain.
# rust-toolchain.toml's `targets` are only added when rustup installs the
# toolchain, not when stable is already there, so add the target here.
step "set-up: rustfmt, clippy, the $TARGET target, qemu-system-arm"
for component in rustfmt clippy; do
    rustup component list --installed | grep -q "^$component" || rustup component add "$component"
done
rustup target list --installed | grep -qx "$TARGET" || rustup target add "$TARGET"
if ! command -v qemu-system-arm >/dev/null 2>&1; then
    # The firmware tests boot it; Debian/Ubuntu's package, as root or sudo.
    if [ "$(id -u)" -eq 0 ]; then
        sudo=()
    elif command -v sudo >/dev/null 2>&1 && sudo -n true 2>/dev/null; then
        sudo=(sudo)
    else
        echo "qemu-system-arm is missing and this user cannot install it (needs root or sudo):" >&2
        echo "  install it (Debian/Ubuntu: apt-get install qemu-system-arm), then run this again" >&2
        exit 2
    fi
    if ! command -v apt-get >/dev/null 2>&1; then
        echo "qemu-system-arm is missing and there is no apt-get: install it with this system's" >&2
        echo "  package manager (e.g. dnf install qemu-system-arm), then run this again" >&2
        exit 2
    fi
    export DEBIAN_FRONTEND=noninteractive
    ${sudo[@]+"${sudo[@]}"} apt-get update -q
    ${sudo[@]+"${sudo[@]}"} apt-get install -y -q --no-install-recommends qemu-system-arm
fi
qemu-system-arm --version | head -n 1
cargo --version

step "cargo fmt --all --check"
cargo fmt --all --check

step "cargo clippy --workspace --all-targets -- -D warnings"
cargo clippy --workspace --all-targets -- -D warnings

step "cargo doc --workspace --no-deps, warnings denied"
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps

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
