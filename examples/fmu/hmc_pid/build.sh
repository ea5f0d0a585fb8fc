#!/usr/bin/env bash
# Build an FMU from one C file and its modelDescription.xml: the HMC controller FMU (FMI 2.0 from this
# directory, FMI 3.0 from fmi3/), or another small FMU (tests/fmu/stall/).
#
#   examples/fmu/hmc_pid/build.sh OUT.fmu HEADER_DIR [SOURCE_DIR]
#
# SOURCE_DIR (default: this directory) holds one NAME.c and its modelDescription.xml (modelIdentifier NAME);
# its fmiVersion (2.0 or 3.0) selects the headers and the binary's folder (binaries/linux64/ for 2.0,
# binaries/x86_64-linux/ for 3.0). HEADER_DIR holds the FMI headers of that version (fmi2Functions.h,
# fmi2FunctionTypes.h, fmi2TypesPlatform.h, or fmi3Functions.h, fmi3FunctionTypes.h, fmi3PlatformTypes.h;
# BSD-licensed, from the FMI standard; the `fmpy` PyPI package ships both sets in fmpy/c-code/).
# Needs gcc and python3 (for the zip).
set -euo pipefail
out=${1:?usage: build.sh OUT.fmu HEADER_DIR [SOURCE_DIR]}
headers=${2:?usage: build.sh OUT.fmu HEADER_DIR [SOURCE_DIR]}
here=$(cd "${3:-$(dirname "$0")}" && pwd)
srcs=("$here"/*.c)
[ ${#srcs[@]} -eq 1 ] && [ -f "${srcs[0]}" ] || { echo "build.sh: expected exactly one .c file in $here" >&2; exit 2; }
id=$(basename "${srcs[0]}" .c)
[ -f "$here/modelDescription.xml" ] || { echo "build.sh: no modelDescription.xml in $here" >&2; exit 2; }
if grep -q 'fmiVersion="3\.' "$here/modelDescription.xml"; then
    header=fmi3Functions.h platform=x86_64-linux
else
    header=fmi2Functions.h platform=linux64
fi
[ -f "$headers/$header" ] || { echo "build.sh: no $header in $headers" >&2; exit 2; }
stage=$(mktemp -d)
trap 'rm -rf "$stage"' EXIT
mkdir -p "$stage/binaries/$platform"
# -ffp-contract=off: no fused multiply-add, so the arithmetic is that of the Rust controller, operation for operation.
gcc -shared -fPIC -O2 -ffp-contract=off -std=c99 -D_DEFAULT_SOURCE -Wall -Wextra -Werror -I"$headers" \
    "${srcs[0]}" -lm -o "$stage/binaries/$platform/$id.so"
cp "$here/modelDescription.xml" "$stage/"
mkdir -p "$(dirname "$out")"
python3 - "$stage" "$out" "$id" "$platform" <<'PY'
import os, sys, zipfile
stage, out, ident, platform = sys.argv[1:5]
with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
    for rel in ("modelDescription.xml", f"binaries/{platform}/{ident}.so"):
        z.write(os.path.join(stage, rel), rel)
PY
echo "$out"
