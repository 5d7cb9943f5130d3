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
pip_peer "cyclonedds.domain, cyclonedds.idl" cyclonedds==11.0.1
