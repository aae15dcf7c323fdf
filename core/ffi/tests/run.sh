#!/usr/bin/env bash
# Builds the C ABI's staticlib, compiles tests/host_test.c with gcc against it and lense.h,
# runs it on the firmware example's views; then builds it with one check made to fail and
# requires that run to exit non-zero. Exits 0 only when both behave.
set -euo pipefail
cd "$(dirname "$0")/../../.."
cargo build -p lense-ffi
TARGET="${CARGO_TARGET_DIR:-target}/debug"
OUT="$(mktemp -d)"
trap 'rm -rf "$OUT"' EXIT
build() {
  gcc -std=c11 -Wall -Wextra -Werror -O1 "$@" -I core/ffi/include core/ffi/tests/host_test.c \
    "$TARGET/liblense_ffi.a" -lpthread -ldl -lm -o "$OUT/host_test"
}
build
"$OUT/host_test" firmware-example/data
build -DLENSE_FAIL_CHECK
if "$OUT/host_test" firmware-example/data > "$OUT/fail.log"; then
  echo "the C test passed although a check was made to fail" >&2
  exit 1
fi
grep -q "SOME CHECKS FAILED" "$OUT/fail.log"
echo "the C test with a failing check exited non-zero, as it must"
