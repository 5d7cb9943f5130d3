# Sourced by the crates' ci/install-peers.sh: sets $venv to the peers' python venv
# ($ROSI_PEER_VENV, default /tmp/rosi-peers-venv) and creates it if missing, installing
# python3-venv first where the system python lacks it.
venv="${ROSI_PEER_VENV:-/tmp/rosi-peers-venv}"

if ! python3 -c 'import venv, ensurepip' >/dev/null 2>&1; then
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq python3-venv
fi
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
fi
