#!/usr/bin/env bash
# Installs the Debian packages oos builds against, only those that are missing.
# Skips apt-get entirely (update included) when everything is already there.
set -euo pipefail

# OMPL (libompl-dev): the sampling planner of arm motions (kin_core's JointPathPlanner).
# iproute2: `ip netns`, for `oos deploy netns` and tests/deploy.
packages=(libeigen3-dev liborocos-kdl-dev libfcl-dev libompl-dev g++ make iproute2)
# Debian's own python3 needs venv and headers as packages; other Pythons bring them along.
if ! python3 -c 'import ensurepip, venv' 2>/dev/null; then packages+=(python3-venv); fi
if ! python3 -c 'import sysconfig, os, sys; sys.exit(not os.path.exists(sysconfig.get_paths()["include"] + "/Python.h"))'; then
  packages+=(python3-dev)
fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0

echo "setup: installing Debian packages: ${missing[*]}"
sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"
$sudo apt-get update -qq
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
