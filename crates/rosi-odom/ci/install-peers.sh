#!/usr/bin/env bash
# Installs the outside peer of the rosi-odom interop test: `evo` (PyPI), the trajectory
# evaluation tool whose TUM format `rosi_odom::tum` writes, into the venv of
# crates/rosi-driver/ci/install-peers.sh ($ROSI_PEER_VENV, default /tmp/rosi-peers-venv),
# which is created here if missing. The test finds the python at $ROSI_PEER_PYTHON, else at
# $ROSI_PEER_VENV/bin/python, else at /tmp/rosi-peers-venv/bin/python. Idempotent.
set -euo pipefail

# shellcheck source=../../../.ci/peer-venv.sh
source "$(dirname "$0")/../../../.ci/peer-venv.sh"
pip_peer "evo.core.metrics, evo.core.sync, evo.tools.file_interface" evo==1.38.1
