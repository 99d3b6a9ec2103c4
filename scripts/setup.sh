#!/usr/bin/env bash
# Sets up decm_fast on a fresh Debian machine, idempotently:
#   1. system packages (SuiteSparse for CHOLMOD, OpenBLAS, a compiler, Python headers, venv);
#   2. a virtual environment in .venv;
#   3. an editable install of the project with every extra.
# A second run finds everything in place and only checks it (a few seconds).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

PYTHON=${PYTHON:-python3}
need=()
have_pkg() { dpkg-query -W -f='${Status}' "$1" 2>/dev/null | grep -q "install ok installed"; }
# CHOLMOD headers and library; OpenBLAS so that CHOLMOD does not run on the reference BLAS (~4x slower).
for pkg in libsuitesparse-dev libopenblas0-pthread; do have_pkg "$pkg" || need+=("$pkg"); done
command -v gcc >/dev/null 2>&1 || need+=(build-essential)
if ! command -v "$PYTHON" >/dev/null 2>&1; then
  need+=(python3 python3-venv python3-dev); PYTHON=python3
else
  "$PYTHON" -c "import venv, ensurepip" >/dev/null 2>&1 || need+=(python3-venv)
  "$PYTHON" - <<'PY' >/dev/null 2>&1 || need+=(python3-dev)
import os, sysconfig, sys
sys.exit(0 if os.path.exists(os.path.join(sysconfig.get_paths()["include"], "Python.h")) else 1)
PY
fi
if [ ${#need[@]} -gt 0 ]; then
  echo "setup: installing system packages: ${need[*]}"
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${need[@]}"
fi

[ -x .venv/bin/python ] || "$PYTHON" -m venv .venv

# Reinstall only when the project metadata changed: the install is editable, code changes need none.
stamp=.venv/.decm_fast-installed
want=$(sha256sum pyproject.toml | cut -d' ' -f1)
if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want" ] || ! .venv/bin/python -c "import decm_fast" >/dev/null 2>&1; then
  echo "setup: installing decm_fast and its extras into .venv (first time: about a minute)"
  .venv/bin/python -m pip install -q --upgrade pip
  .venv/bin/python -m pip install -q -e ".[all]"
  echo "$want" > "$stamp"
fi
