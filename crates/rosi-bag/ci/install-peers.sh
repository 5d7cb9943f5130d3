#!/usr/bin/env bash
# Installs the outside peers of the rosi-bag interop tests: the python MCAP readers and
# writers `mcap` + `mcap-ros2-support` (Foxglove's) and `rosbags`, from PyPI, into the venv
# of crates/rosi-driver/ci/install-peers.sh ($ROSI_PEER_VENV, default /tmp/rosi-peers-venv),
# which is created here if missing. The tests find the python at $ROSI_PEER_PYTHON, else
# at $ROSI_PEER_VENV/bin/python, else at /tmp/rosi-peers-venv/bin/python. Idempotent.
set -euo pipefail

# shellcheck source=../../../.ci/peer-venv.sh
source "$(dirname "$0")/../../../.ci/peer-venv.sh"
pip_peer "mcap.reader, mcap_ros2.decoder, rosbags.rosbag2, rosbags.typesys" \
    mcap==1.6.0 mcap-ros2-support==0.6.0 rosbags==0.11.9 zstandard==0.26.0 lz4==4.4.5
