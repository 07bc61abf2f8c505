#!/usr/bin/env bash
# Installs the system packages ridepool needs on a fresh Debian machine:
# cmake and libclang-dev for the HiGHS solver (built from source by the `highs` crate), and
# fonts-dejavu-core for the text of the figures.
set -euo pipefail
need=()
for p in cmake libclang-dev fonts-dejavu-core; do
  dpkg -s "$p" >/dev/null 2>&1 || need+=("$p")
done
if ((${#need[@]})); then
  SUDO=""
  [[ $(id -u) -eq 0 ]] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${need[@]}"
fi
