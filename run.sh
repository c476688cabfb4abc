#!/usr/bin/env bash
# One entry point that does ALL the set-up on a fresh Debian machine (as root), then runs:
#   ./run.sh app [vgn-app options]   start the web app on the shipped checkpoint (http://127.0.0.1:8080)
#   ./run.sh test [pytest options]   run the test suite (browser tests included)
#   ./run.sh setup                   only install
# Set-up: Debian packages (libusb-1.0-0 for Open3D, EGL/Mesa for the optional EGL renderer,
# chromium for the browser tests, python3-venv), a virtualenv in .venv, torch==2.13.0 first
# (the CPU wheel on disk here), then the project with its dev and cluster extras.
set -euo pipefail
cd "$(dirname "$0")"
VENV=.venv
STAMP=$VENV/.installed

need_apt=()
for pkg in libusb-1.0-0 libegl1 libegl-mesa0 libgl1-mesa-dri chromium; do
  dpkg -s "$pkg" >/dev/null 2>&1 || need_apt+=("$pkg")
done
python3 -m venv --help >/dev/null 2>&1 || need_apt+=(python3-venv)
command -v python3 >/dev/null 2>&1 || need_apt+=(python3 python3-venv)
if [ ${#need_apt[@]} -gt 0 ]; then
  if [ "$(id -u)" -ne 0 ]; then
    echo "run.sh: need Debian packages ${need_apt[*]}; run as root or install them first" >&2
    exit 1
  fi
  echo "run.sh: installing Debian packages: ${need_apt[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${need_apt[@]}" >/dev/null
fi

if [ ! -f "$STAMP" ] || [ pyproject.toml -nt "$STAMP" ]; then
  echo "run.sh: setting up $VENV"
  [ -x "$VENV/bin/python" ] || python3 -m venv "$VENV"
  "$VENV/bin/python" -m pip install -q --upgrade pip >/dev/null 2>&1 || true
  # torch first, pinned: a free range lets pip pick a multi-GB CUDA build
  "$VENV/bin/python" -m pip install -q "torch==2.13.0"
  "$VENV/bin/python" -m pip install -q -e ".[dev,cluster]"
  touch "$STAMP"
fi

cmd=${1:-app}
[ $# -gt 0 ] && shift
case "$cmd" in
  setup) echo "run.sh: set-up done" ;;
  app) exec "$VENV/bin/vgn-app" "$@" ;;
  test)
    # pytest exits 5 when it collects nothing: that is a failure here too
    exec "$VENV/bin/python" -m pytest -p no:cacheprovider -q "$@" ;;
  *) echo "usage: ./run.sh [setup|app|test] [args...]" >&2; exit 2 ;;
esac
