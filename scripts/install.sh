#!/usr/bin/env bash
# Create the project venv: CPU torch pinned by constraints.txt, then the package with dev extras.
# GPU users: create the venv yourself, `pip install torch` of your choice, then
# `pip install -e ".[dev]"` (without -c constraints.txt).
set -euo pipefail
VENV=${VENV:-.venv}
PY=${PY:-python3}
# Open3D needs libusb-1.0 to import; the offscreen renderer needs Vulkan (mesa). Install when root.
if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
  if ! ldconfig -p 2>/dev/null | grep -q libusb-1.0.so.0 || ! ldconfig -p 2>/dev/null | grep -q libvulkan.so.1; then
    (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
      libusb-1.0-0 libvulkan1 mesa-vulkan-drivers libegl1 libgl1 >/dev/null) \
      || echo "install.sh: could not install Debian packages for Open3D; rendering falls back" >&2
  fi
fi
if [ ! -x "$VENV/bin/python" ]; then
  "$PY" -m venv "$VENV"
fi
"$VENV/bin/python" -m pip install -q --upgrade pip
"$VENV/bin/python" -m pip install -q -c constraints.txt torch
"$VENV/bin/python" -m pip install -q -c constraints.txt -e ".[dev]"
echo "install.sh: environment ready in $VENV"
