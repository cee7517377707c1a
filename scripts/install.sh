#!/usr/bin/env bash
# Create the project venv: CPU torch pinned by constraints.txt, then the package with dev extras.
# GPU users: create the venv yourself, `pip install torch` of your choice, then
# `pip install -e ".[dev]"` (without -c constraints.txt).
set -euo pipefail
VENV=${VENV:-.venv}
PY=${PY:-python3}
# Open3D needs libusb-1.0 to import; its offscreen renderer needs Vulkan (Mesa's software driver),
# the legacy fallback renderer EGL/GL (Mesa). Installed when root and missing.
PKGS="libusb-1.0-0 libvulkan1 mesa-vulkan-drivers libegl1 libegl-mesa0 libgl1 libgl1-mesa-dri"
if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1 && command -v dpkg >/dev/null 2>&1; then
  missing=$(for p in $PKGS; do dpkg -s "$p" >/dev/null 2>&1 || echo "$p"; done)
  if [ -n "$missing" ]; then
    (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $missing >/dev/null) \
      || echo "install.sh: could not install $missing; Open3D rendering falls back to matplotlib" >&2
  fi
fi
if [ ! -x "$VENV/bin/python" ]; then
  "$PY" -m venv "$VENV"
fi
"$VENV/bin/python" -m pip install -q --upgrade pip
"$VENV/bin/python" -m pip install -q -c constraints.txt torch
"$VENV/bin/python" -m pip install -q -c constraints.txt -e ".[dev]"
echo "install.sh: environment ready in $VENV"
