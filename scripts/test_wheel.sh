#!/usr/bin/env bash
# Installs the wheel and the sdist in dist/ into clean virtualenvs (only the declared dependencies
# and the `envs` extra) and runs scripts/smoke_test.py in each. The wheel's test runs with no Rust
# on PATH; the sdist is built from source by pip (cargo reuses CARGO_TARGET_DIR if set).
set -euo pipefail
dist=$(cd "${1:?usage: test_wheel.sh DIST [PYTHON]}" && pwd)
python=${2:-python3}
smoke=$(cd "$(dirname "$0")" && pwd)/smoke_test.py
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
wheels=("$dist"/cvasoccer-*-abi3-*.whl)
sdists=("$dist"/cvasoccer-*.tar.gz)
[[ ${#wheels[@]} -eq 1 && -f ${wheels[0]} ]] || { echo "expected one abi3 wheel in $dist" >&2; exit 1; }
[[ ${#sdists[@]} -eq 1 && -f ${sdists[0]} ]] || { echo "expected one sdist in $dist" >&2; exit 1; }
pip_install() { "$1/bin/python" -m pip install --quiet --disable-pip-version-check "${@:2}"; }

"$python" -m venv "$tmp/wheel"
pip_install "$tmp/wheel" --only-binary=:all: "${wheels[0]}[envs]"
# No Rust: a PATH with the virtualenv and the system directories only.
(cd "$tmp" && env PATH="$tmp/wheel/bin:/usr/local/bin:/usr/bin:/bin" "$tmp/wheel/bin/python" "$smoke" --no-rust)

"$python" -m venv "$tmp/sdist"
pip_install "$tmp/sdist" "${sdists[0]}[envs]"
(cd "$tmp" && "$tmp/sdist/bin/python" "$smoke")
