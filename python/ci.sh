#!/usr/bin/env bash
# CI for the Python package, called by .ci/run after `cargo test --release`: a fresh virtual
# environment, the README's install command (`pip install ./python`), then pytest on
# python/tests. Works on a bare Debian machine: installs python3-venv when venv is missing, and
# Debian's python3-openvdb so the tests can compare with OpenVDB itself. The extension is built
# with the release profile into the workspace's target/, so it reuses the library that
# `cargo test --release` compiled.
set -euo pipefail
cd "$(dirname "$0")/.."
echo "== python package (python/ci.sh)"
start=$(date +%s)
PY=${PYTHON:-python3}
command -v "$PY" >/dev/null || { echo "python/ci.sh: $PY not found (apt-get install python3)" >&2; exit 1; }

apt_install() {
  # As root on Debian; the caller decides whether a failure matters.
  command -v apt-get >/dev/null && [ "$(id -u)" = 0 ] || return 1
  if [ -z "${APT_UPDATED:-}" ]; then apt-get update -qq >/dev/null && APT_UPDATED=1; fi
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "$@" >/dev/null
}

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
venv_dir=$work/venv
if ! "$PY" -m venv "$venv_dir" >/dev/null 2>&1; then
  echo "== $PY -m venv failed: installing python3-venv"
  apt_install python3-venv || { echo "python/ci.sh: cannot install python3-venv" >&2; exit 1; }
  rm -rf "$venv_dir"
  "$PY" -m venv "$venv_dir"
fi
# OpenVDB's own Python binding, for the comparison test. Debian's imports only under
# /usr/bin/python3; the test shells out to it. Without it that test is skipped with a message.
if [ -x /usr/bin/python3 ] && ! /usr/bin/python3 -c "import pyopenvdb, numpy" 2>/dev/null; then
  echo "== apt-get install python3-openvdb (OpenVDB's binding, for the comparison test)"
  apt_install python3-openvdb python3-numpy ||
    echo "python/ci.sh: python3-openvdb could not be installed: the OpenVDB comparison will be skipped"
fi
pip=("$venv_dir/bin/python" -m pip --quiet --disable-pip-version-check)
"${pip[@]}" install pytest numpy
t_setup=$(date +%s)

# The CLI is what the tests compare `brume.vdb` with (`brume probe`, `brume info`). Asked for
# as `cargo test` builds it, so that after `cargo test --release` (as in .ci/run) this is a
# no-op: `cargo build --bin brume` would resolve features without the dev-dependencies and
# build the library a second time.
cargo test --release --no-run --test cli --quiet
echo "== cargo clippy -p brume-python"
cargo clippy --release -p brume-python --quiet -- -D warnings
echo "== pip install ./python (the README's command)"
"${pip[@]}" install ./python
t_install=$(date +%s)
echo "python/ci.sh: venv and packages $((t_setup - start)) s, lint, build and install $((t_install - t_setup)) s"

echo "== pytest python/tests"
set +e
"$venv_dir/bin/python" -m pytest -q -rs python/tests
rc=$?
set -e
if [ "$rc" = 5 ]; then
  # pytest's "no tests collected": the package's tests went missing, which is a failure here.
  echo "python/ci.sh: pytest collected no tests" >&2
  exit 1
fi
exit "$rc"
