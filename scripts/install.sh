#!/usr/bin/env bash
# Create the project venv: the CPU build of torch at the version constraints.txt pins, then the
# package with dev extras.
#
#   bash scripts/install.sh [--dry-run] [--torch-index URL|auto|none]
#
# Which torch: the PyPI wheel of torch for Linux x86_64 is the multi-GB CUDA build, so the CPU build
# is taken from PyTorch's own CPU wheel index when that is reachable:
#   --torch-index URL   (or TORCH_INDEX=URL) install torch from that index (e.g. a mirror of it);
#   --torch-index auto  (the default) use https://download.pytorch.org/whl/cpu when it answers within
#                       5 s, otherwise pip's configured indexes and find-links (a machine with a local
#                       CPU wheel, like the one this project is developed on);
#   --torch-index none  pip's configured indexes only. With only the public package index this gives
#                       the CUDA build of the pinned version (works on a CPU, but a large download).
# GPU users: TORCH_INDEX=keep keeps the torch already in the venv (install yours first), or create the
# venv yourself and run `pip install -e ".[dev]"` without -c constraints.txt.
# --dry-run prints what would be installed, from where, and exits without changing anything.
set -euo pipefail
VENV=${VENV:-.venv}
PY=${PY:-python3}
TORCH_INDEX=${TORCH_INDEX:-auto}
CPU_INDEX=https://download.pytorch.org/whl/cpu
DRY=0
while [ $# -gt 0 ]; do
  case "$1" in
    --dry-run) DRY=1 ;;
    --torch-index) TORCH_INDEX=${2:?--torch-index needs a value}; shift ;;
    --torch-index=*) TORCH_INDEX=${1#*=} ;;
    *) echo "install.sh: unknown argument $1 (see the comment at the top of scripts/install.sh)" >&2; exit 2 ;;
  esac
  shift
done
TORCH_REQ=$(grep -E '^torch[=<>~ ]' constraints.txt | head -n1 | tr -d ' ')
[ -n "$TORCH_REQ" ] || { echo "install.sh: constraints.txt pins no torch" >&2; exit 2; }

reachable() {  # does a pip index answer at $1? (python's urllib: no curl needed)
  "$PY" - "$1" <<'PYEOF' >/dev/null 2>&1
import sys, urllib.request
urllib.request.urlopen(sys.argv[1].rstrip("/") + "/torch/", timeout=5)
PYEOF
}

case "$TORCH_INDEX" in
  auto) if reachable "$CPU_INDEX"; then INDEX=$CPU_INDEX; WHY="PyTorch's CPU wheel index answered";
        else INDEX=""; WHY="pip's configured indexes and find-links (PyTorch's CPU wheel index is not reachable)"; fi ;;
  none) INDEX=""; WHY="pip's configured indexes and find-links (--torch-index none)" ;;
  keep) INDEX=""; WHY="the torch already in $VENV (TORCH_INDEX=keep)" ;;
  *) INDEX=$TORCH_INDEX; WHY="named by --torch-index / TORCH_INDEX" ;;
esac

if [ "$DRY" = 1 ]; then
  echo "install.sh --dry-run: venv $VENV (python: $PY)"
  if [ "$TORCH_INDEX" = keep ]; then
    echo "  torch: kept as installed ($WHY)"
  elif [ -n "$INDEX" ]; then
    echo "  torch: $TORCH_REQ from $INDEX ($WHY)"
  else
    echo "  torch: $TORCH_REQ from $WHY"
    url=$("$PY" -m pip install --dry-run --no-deps --ignore-installed --report - -q "$TORCH_REQ" 2>/dev/null \
      | "$PY" -c 'import json,sys; print(*[i["download_info"]["url"] for i in json.load(sys.stdin)["install"]])') || url=""
    if [ -z "$url" ]; then
      echo "  (pip could not resolve $TORCH_REQ here)"
    else
      echo "  resolves to: $url"
      case "$url" in *%2Bcpu*|*+cpu*) ;; *)
        echo "  note: not a CPU build (PyPI's Linux x86_64 torch is the CUDA one, GBs with its nvidia-* wheels);"
        echo "        pass --torch-index $CPU_INDEX (or a mirror of it) where that is reachable" ;; esac
    fi
  fi
  echo "  then: pip install -c constraints.txt -e \".[dev]\""
  exit 0
fi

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
if [ "$TORCH_INDEX" = keep ]; then
  "$VENV/bin/python" -c "import torch" || { echo "install.sh: TORCH_INDEX=keep but $VENV has no torch" >&2; exit 2; }
  "$VENV/bin/python" -m pip install -q -e ".[dev]"
else
  if [ -n "$INDEX" ]; then
    echo "install.sh: torch ($TORCH_REQ) from $INDEX"
    "$VENV/bin/python" -m pip install -q --index-url "$INDEX" "$TORCH_REQ"
  else
    echo "install.sh: torch ($TORCH_REQ) from $WHY"
    "$VENV/bin/python" -m pip install -q -c constraints.txt torch
  fi
  "$VENV/bin/python" -m pip install -q -c constraints.txt -e ".[dev]"
fi
"$VENV/bin/python" -c "import torch; print('install.sh: environment ready in $VENV: torch', torch.__version__,
      '(CUDA build)' if torch.version.cuda else '(CPU build)')"
