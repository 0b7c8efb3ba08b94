#!/usr/bin/env bash
# Times Open3D's plane + DBSCAN segmentation on the shared captures, for comparison with
# `cargo bench --bench vision` (see BENCHMARKS.md, section vision).
# Makes its own virtualenv (benches/.venv-open3d, ignored by git) on first use.
# Debian's libusb-1.0-0 is needed by `import open3d`; install it as root if it is missing.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
venv="${OPEN3D_VENV:-$here/.venv-open3d}"
if ! ldconfig -p 2>/dev/null | grep -q libusb-1.0; then
    if [ "$(id -u)" = 0 ]; then
        apt-get update -qq && apt-get install -y -qq libusb-1.0-0 >/dev/null
    else
        echo "libusb-1.0-0 missing: apt-get install libusb-1.0-0" >&2
    fi
fi
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
    "$venv/bin/pip" install -q --upgrade pip
    "$venv/bin/pip" install -q open3d
fi
data="${1:-$here/../../shared/data/pointclouds}"
exec "$venv/bin/python" "$here/open3d_bench.py" "$data"
