#!/usr/bin/env bash
# Runs the occupancy benchmarks (`cargo bench --bench occupancy`) on a machine with an
# NVIDIA GPU, and prints their table last. docs/benchmarks.md says how to read it.
#
#   scripts/gpu-bench.sh            builds and runs with cargo
#   scripts/gpu-bench.sh BINARY     runs a bench binary built elsewhere (for a machine
#                                   without Rust: `cargo bench --bench occupancy --no-run`
#                                   prints its path), from the package's root
#
# wgpu needs the Vulkan loader and the driver's ICD. Where the system has no loader
# (`ldconfig -p` lists no libvulkan.so.1), the script unpacks the .deb packages in .gl/,
# fetched beforehand on a machine with apt:
#   mkdir -p .gl && (cd .gl && apt-get download libvulkan1)
# Set SDFMARCH_BENCH_QUICK=1 for the short run.
set -euo pipefail
cd "$(dirname "$0")/.."

if ! ldconfig -p | grep 'libvulkan\.so\.1' >/dev/null; then
    debs=(.gl/*.deb)
    if [ ! -e "${debs[0]}" ]; then
        echo "gpu-bench: no Vulkan loader (libvulkan.so.1) on this machine, and no .gl/*.deb to unpack" >&2
        exit 1
    fi
    for f in "${debs[@]}"; do dpkg -x "$f" /; done
    ldconfig
fi
if [ -z "${VK_DRIVER_FILES:-}" ]; then
    for icd in /usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json /usr/share/vulkan/icd.d/nvidia_icd.json \
        /etc/vulkan/icd.d/nvidia_icd.json; do
        if [ -f "$icd" ]; then
            export VK_DRIVER_FILES="$icd"
            break
        fi
    done
fi
export WGPU_BACKEND="${WGPU_BACKEND:-vulkan}"

if [ $# -ge 1 ]; then
    "$1" --bench
else
    cargo bench --bench occupancy
fi
cat "${CARGO_TARGET_DIR:-target}/sdfmarch-bench/occupancy.md"
