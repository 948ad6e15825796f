#!/usr/bin/env bash
# One-time, idempotent set-up: Vulkan (lavapipe when no GPU), .venv, torch, gentp.
# Repeated runs are quick no-ops (a stamp keyed by pyproject.toml and this script).
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
VENV=.venv
STAMP=$VENV/.gentp-setup
want=$(cat pyproject.toml scripts/setup.sh | sha256sum | cut -c1-16)

say() { echo "[setup] $*"; }

probe_vulkan() {
  # SAPIEN needs a Vulkan device with VK_KHR_external_semaphore_fd (lavapipe >= Mesa 24.3).
  "$VENV/bin/python" - <<'PYEOF' >/dev/null 2>&1
import sapien
sapien.render.RenderSystem()
PYEOF
}

install_lavapipe() {
  if [ "$(id -u)" != 0 ]; then
    say "no usable Vulkan device. Run as root, then re-run make:"
    echo "  sudo apt-get update && sudo apt-get install -y mesa-vulkan-drivers libvulkan1"
    echo "  (on Debian 12 add bookworm-backports and install mesa-vulkan-drivers from it: Mesa >= 24.3 is needed)"
    exit 1
  fi
  export DEBIAN_FRONTEND=noninteractive
  say "installing Mesa lavapipe (software Vulkan)"
  apt-get update -qq
  apt-get install -y -qq mesa-vulkan-drivers libvulkan1 >/dev/null
  if probe_vulkan; then return; fi
  codename=$(. /etc/os-release && echo "${VERSION_CODENAME:-}")
  if [ "$codename" = bookworm ]; then
    say "Debian 12's Mesa is too old for SAPIEN; taking mesa-vulkan-drivers from bookworm-backports"
    echo "deb http://deb.debian.org/debian bookworm-backports main" > /etc/apt/sources.list.d/gentp-backports.list
    apt-get update -qq
    apt-get install -y -qq -t bookworm-backports mesa-vulkan-drivers >/dev/null
  fi
}

if [ -f "$STAMP" ] && [ "$(cat "$STAMP")" = "$want" ] && probe_vulkan; then
  exit 0
fi

if [ ! -x "$VENV/bin/python" ]; then
  say "creating $VENV"
  "$PY" -m venv "$VENV"
fi
PIP="$VENV/bin/pip --disable-pip-version-check -q"
if ! "$VENV/bin/python" -c "import torch" 2>/dev/null; then
  say "installing torch (local CPU build torch==2.13.0 when available, else the default build)"
  $PIP install torch==2.13.0 2>/dev/null || $PIP install torch
fi
say "installing gentp and its dependencies"
$PIP install -e ".[dev,ray]" 2>&1 | grep -v "^WARNING: Location" || true
"$VENV/bin/python" -c "import gentp_cli, mani_skill, sapien" 

if ! probe_vulkan; then
  install_lavapipe
  if ! probe_vulkan; then
    say "still no usable Vulkan device after installing lavapipe; see scripts/setup.sh"
    exit 1
  fi
fi
echo "$want" > "$STAMP"
say "ready: $VENV/bin/gentp"
