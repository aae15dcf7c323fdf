#!/usr/bin/env bash
# Builds the C ABI's staticlib for thumbv7em-none-eabihf, compiles main.c with Debian's
# arm-none-eabi-gcc and newlib against it and lense.h (the views, the host's answers and the
# host-taught image embedded by gen_views.py), links it with lense.ld (1 MiB flash,
# 128 KiB RAM) and runs it under QEMU (mps2-an386, semihosting); then builds it with one
# check made to fail and requires that run to exit non-zero. Exits 0 only when both behave.
# Needs: apt-get install -y gcc-arm-none-eabi libnewlib-arm-none-eabi; qemu-system-arm on
# PATH; rustup target add thumbv7em-none-eabihf.
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build -p lense-ffi --release --target thumbv7em-none-eabihf
LIB="${CARGO_TARGET_DIR:-target}/thumbv7em-none-eabihf/release/liblense_ffi.a"
OUT="$(mktemp -d)"
trap 'rm -rf "$OUT"' EXIT
C=firmware-example/c
python3 "$C/gen_views.py" firmware-example/data "$OUT/views.c"
CFLAGS=(-mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 -std=c11 -Os -g
  -Wall -Wextra -Werror -ffunction-sections -fdata-sections -I core/ffi/include -I "$C")
build() {
  arm-none-eabi-gcc "${CFLAGS[@]}" "$@" -c "$C/main.c" -o "$OUT/main.o"
  arm-none-eabi-gcc "${CFLAGS[@]}" -c "$OUT/views.c" -o "$OUT/views.o"
  arm-none-eabi-gcc "${CFLAGS[@]}" --specs=nano.specs --specs=nosys.specs -nostartfiles \
    -T "$C/lense.ld" -Wl,--gc-sections -Wl,--no-warn-execstack -Wl,-Map="$OUT/lense-c.map" \
    "$OUT/main.o" "$OUT/views.o" "$LIB" -o "$OUT/lense-c.elf"
}
run() {
  timeout 900 qemu-system-arm -cpu cortex-m4 -machine mps2-an386 -nographic \
    -semihosting-config enable=on,target=native -kernel "$OUT/lense-c.elf"
}
build
arm-none-eabi-size -A "$OUT/lense-c.elf" | grep -v "^.debug\|^.comment\|^.ARM.attributes"
run
build -DLENSE_FAIL_CHECK
if run > "$OUT/fail.log" 2>&1; then
  cat "$OUT/fail.log"
  echo "the C firmware passed although a check was made to fail" >&2
  exit 1
fi
grep -q "SOME CHECKS FAILED" "$OUT/fail.log"
grep "FAIL" "$OUT/fail.log"
echo "the C firmware with a failing check exited non-zero, as it must"
