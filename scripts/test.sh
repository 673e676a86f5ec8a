#!/usr/bin/env bash
# The one test command: installs what the checks need on a fresh Debian
# machine with rustup, then runs every check. CI (.ci/run) calls exactly this.
#
#   scripts/test.sh            everything
#   FUZZ_SECONDS=600 scripts/test.sh    a longer fuzz pass of the frame decoder (default 60 s)
#   ONBOARD_FUZZ_SECONDS=60 scripts/test.sh   of each of the boat's other parsers (default 15 s)
#   LAKEPATROL_ARDUROVER=/path/to/ardurover scripts/test.sh   also fly the real ArduPilot Rover (SITL)
#
# Reuses $CARGO_TARGET_DIR and $LAKEPATROL_VENV if set (CI keeps both
# outside the clone); everything is (re)installed into them each run.
set -euo pipefail
cd "$(dirname "$0")/.."

step() { printf '\n==> %s\n' "$*"; }

# Debian packages the checks need, installed only if missing: Python for
# the trainer; the aarch64 cross toolchain and qemu for the Raspberry Pi build;
# binutils' nm and strings, which read the boat binary for simulator code.
apt_packages=(python3 python3-venv python3-pip binutils gcc-aarch64-linux-gnu libc6-dev-arm64-cross qemu-user-static)
missing=()
for p in "${apt_packages[@]}"; do
    dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p")
done
if ((${#missing[@]})); then
    step "apt: ${missing[*]}"
    sudo_cmd=""
    [ "$(id -u)" -eq 0 ] || sudo_cmd="sudo"
    $sudo_cmd apt-get update -qq
    $sudo_cmd apt-get install -y -qq "${missing[@]}"
fi

step "toolchain and tools"
if ! command -v rustup >/dev/null 2>&1; then
    echo "scripts/test.sh: rustup is required (https://rustup.rs); it is not on PATH" >&2
    exit 1
fi
rustup component add rustfmt clippy
rustup target add thumbv7em-none-eabihf aarch64-unknown-linux-gnu
cargo install cargo-fuzz --version 0.13.2 --locked

step "Python venv (torch, onnx, onnxruntime, maturin)"
venv="${LAKEPATROL_VENV:-$PWD/.venv}"
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/python" -m pip install -q --upgrade pip
"$venv/bin/python" -m pip install -q -r trainer_export/requirements.txt
# ONNX Runtime for `onboard --features ort` comes from the wheel just installed.
ORT_DYLIB_PATH="$("$venv/bin/python" -c 'import glob, os, onnxruntime; print(sorted(glob.glob(os.path.join(os.path.dirname(onnxruntime.__file__), "capi", "libonnxruntime.so.*")))[-1])')"
export ORT_DYLIB_PATH

step "format"
cargo fmt --all --check
(cd protocol/fuzz && cargo fmt --check)
(cd onboard/fuzz && cargo fmt --check)

step "clippy"
cargo clippy --workspace --all-targets --locked -- -D warnings
cargo clippy -p onboard --all-targets --features ort --locked -- -D warnings
# The UDP-only boat of docs/deploy.md: `--bin onboard` fails if the feature
# set no longer builds the binary.
cargo clippy -p onboard --bin onboard --no-default-features --features cli --locked -- -D warnings

step "tests"
cargo test --workspace --locked
cargo test -p onboard --features ort --locked --test model

step "aarch64 (Raspberry Pi 4): cross build, every model verified under qemu as a Cortex-A72"
target_dir="${CARGO_TARGET_DIR:-$PWD/target}"
cargo build --locked -p onboard --profile boat --target aarch64-unknown-linux-gnu
pi_onboard="$target_dir/aarch64-unknown-linux-gnu/boat/onboard"
x86_onboard="$target_dir/debug/onboard"
ls -l "$pi_onboard"
# The boat that ships holds no simulator code: nothing of firmware_sim in
# its dependency tree, and (the binary is stripped) none of the
# simulator's names among its strings, which the simulator's own boat
# process is full of.
if cargo tree --locked -p onboard --target aarch64-unknown-linux-gnu -e normal --prefix none | grep -q '^firmware_sim '; then
    echo "the boat build depends on firmware_sim" >&2
    exit 1
fi
simulator_names='firmware_sim|lockstep|sim_boat|HubPoll|sim-hub'
if strings -a "$pi_onboard" | grep -E "$simulator_names"; then
    echo "$pi_onboard holds simulator code (the strings above)" >&2
    exit 1
fi
# (grep -c reads all of strings' output: grep -q would stop early, and
# pipefail would take strings' broken pipe for a failure.)
strings -a "$target_dir/debug/sim_boat" | grep -cE "$simulator_names" >/dev/null \
    || { echo "the check cannot see simulator code: sim_boat has none of its names" >&2; exit 1; }
echo "$pi_onboard: no simulator code (dependency tree and strings)"
compare_dir="$(mktemp -d)"
trap 'rm -rf "$compare_dir"' EXIT
for model in models/*.onnx; do
    name="$(basename "$model" .onnx)"
    # The Pi's tract against PyTorch's golden vectors, ...
    cargo run --quiet --locked -p onboard --profile boat --target aarch64-unknown-linux-gnu -- \
        verify-model "$model" --runtime tract
    # ... and against x86_64 tract's outputs on the same inputs.
    "$x86_onboard" verify-model "$model" --runtime tract --write-golden "$compare_dir/$name.x86_64.golden" >/dev/null
    cargo run --quiet --locked -p onboard --profile boat --target aarch64-unknown-linux-gnu -- \
        verify-model "$model" --runtime tract --golden "$compare_dir/$name.x86_64.golden" | sed 's/^tract:/tract aarch64 vs x86_64:/'
done

step "no_std builds (thumbv7em-none-eabihf, no allocator)"
cargo build --locked -p protocol --target thumbv7em-none-eabihf
cargo build --locked -p onboard --no-default-features --target thumbv7em-none-eabihf

# With $LAKEPATROL_ARDUROVER (an ArduPilot Rover SITL binary, its rover.parm
# beside it) the same loop also flies the real firmware; without, those
# tests are skipped and listed as such (-rs).
step "interop: onboard run against pymavlink as ArduPilot, and the real firmware (${LAKEPATROL_ARDUROVER:-not set: skipped})"
LAKEPATROL_ONBOARD="${CARGO_TARGET_DIR:-$PWD/target}/debug/onboard" \
    "$venv/bin/python" -m pytest -q -rs tests/interop

step "trainer: binding, tests"
(cd trainer_export && VIRTUAL_ENV="$venv" PATH="$venv/bin:$PATH" maturin develop --release --locked -q)
LAKEPATROL_FIRMWARE_SIM="${CARGO_TARGET_DIR:-$PWD/target}/debug/firmware_sim" \
    LAKEPATROL_ONBOARD="${CARGO_TARGET_DIR:-$PWD/target}/debug/onboard" \
    "$venv/bin/python" -m pytest -q trainer_export/tests

# One coverage-guided pass of a fuzz target: seeds from the real files,
# a crash fails the run with the fuzzer's log.
#   fuzz CRATE_DIR TARGET SECONDS MAX_LEN
fuzz() {
    local crate="$1" target="$2" seconds="$3" max_len="$4"
    local target_dir
    target_dir="${CARGO_TARGET_DIR:-$PWD/target}/fuzz-$(basename "$(dirname "$crate")")"
    local corpus="$target_dir/corpus/$target"
    (
        cd "$crate"
        log="$target_dir/$target.log"
        if ! cargo fuzz run --sanitizer none -O --target-dir "$target_dir" "$target" "$corpus" -- \
            -max_total_time="$seconds" -max_len="$max_len" -print_final_stats=1 >"$log" 2>&1; then
            tail -n 60 "$log"
            echo "fuzz: $target found a crash (artifact under $crate/artifacts)" >&2
            exit 1
        fi
        echo "$target: $(grep -E '^stat::number_of_executed_units' "$log" | awk '{print $2}') runs in $seconds s, 0 crashes"
    )
}

fuzz_root="${CARGO_TARGET_DIR:-$PWD/target}"
step "fuzz: decode_frame for ${FUZZ_SECONDS:-60} s"
(
    cd protocol/fuzz
    cargo run --quiet --locked --target-dir "$fuzz_root/fuzz-protocol" --bin seed_corpus -- \
        "$fuzz_root/fuzz-protocol/corpus/decode_frame"
)
fuzz protocol/fuzz decode_frame "${FUZZ_SECONDS:-60}" 64

step "fuzz: the boat's other inputs, ${ONBOARD_FUZZ_SECONDS:-15} s each"
(
    cd onboard/fuzz
    cargo run --quiet --locked --target-dir "$fuzz_root/fuzz-onboard" --bin seed_corpus -- \
        "$fuzz_root/fuzz-onboard/corpus"
)
for target in boat_toml map_folder golden autopilot agent sample_store ezo; do
    fuzz onboard/fuzz "$target" "${ONBOARD_FUZZ_SECONDS:-15}" 65536
done

step "all checks passed"
