# Sourced by the crates' ci/install-peers.sh: sets $venv to the peers' python venv
# ($ROSI_PEER_VENV, default /tmp/rosi-peers-venv) and creates it if missing, installing
# python3-venv first where the system python lacks it; defines pip_peer.
venv="${ROSI_PEER_VENV:-/tmp/rosi-peers-venv}"

if ! python3 -c 'import venv, ensurepip' >/dev/null 2>&1; then
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq python3-venv
fi
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
fi

# pip_peer IMPORTS PACKAGE==VERSION...: installs the pinned packages into the venv unless its
# python can already `import IMPORTS` (comma-separated modules), then prints their versions,
# checks the import and says where the python is.
pip_peer() {
    local imports=$1
    shift
    if ! "$venv/bin/python" -c "import $imports" >/dev/null 2>&1; then
        "$venv/bin/python" -m pip install --quiet --disable-pip-version-check "$@"
    fi
    "$venv/bin/python" -m pip show "${@%%==*}" | grep -E "^(Name|Version):"
    "$venv/bin/python" -c "import $imports"
    echo "ROSI_PEER_PYTHON=$venv/bin/python"
}
