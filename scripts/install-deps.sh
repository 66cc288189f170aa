#!/usr/bin/env bash
# Installs the Debian 12 packages libaecal needs, skipping those already present.
# Non-interactive; uses sudo when not run as root.
# Usage: scripts/install-deps.sh [--test]   (--test adds clang for the libFuzzer tests and
#        chromium for the report's browser test)
set -euo pipefail
packages=(build-essential cmake libeigen3-dev libceres-dev libfmt-dev catch2 libcli11-dev
          nlohmann-json3-dev libasio-dev libbenchmark-dev libopenigtlink-dev)
if [ "${1:-}" = "--test" ]; then
  # clang: the libFuzzer tests; chromium: the HTML report is checked in a real browser;
  # python3: tools/check-test-count and tools/regen-doc-tables (CI checks, docs/testing.md).
  packages+=(clang libclang-rt-14-dev chromium python3)
fi
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages already installed"
  exit 0
fi
sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
