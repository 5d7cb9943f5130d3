#!/usr/bin/env bash
# Installs the outside peers of the rosi-driver interop tests:
# a python venv with Cyclone DDS (PyPI `cyclonedds`, which ships its own libddsc) at
# $ROSI_PEER_VENV (default /tmp/rosi-peers-venv), and iproute2 for the network namespaces.
# The tests find the venv's python at $ROSI_PEER_PYTHON, else at $ROSI_PEER_VENV/bin/python,
# else at /tmp/rosi-peers-venv/bin/python. Idempotent.
set -euo pipefail

if ! command -v ip >/dev/null 2>&1; then
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq iproute2
fi
# shellcheck source=../../../.ci/peer-venv.sh
source "$(dirname "$0")/../../../.ci/peer-venv.sh"
if ! "$venv/bin/python" -c 'import cyclonedds' >/dev/null 2>&1; then
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check cyclonedds==11.0.1
fi
"$venv/bin/python" -m pip show cyclonedds | grep -E "^(Name|Version):"
"$venv/bin/python" -c "import cyclonedds.domain, cyclonedds.idl"
echo "ROSI_PEER_PYTHON=$venv/bin/python"
