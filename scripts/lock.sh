#!/usr/bin/env bash
# Refresh requirements.lock: the exact versions CI tests and the README installs.
#
#   bash scripts/lock.sh            # add what pyproject.toml gained; keeps the other pins
#   bash scripts/lock.sh --upgrade-package numpy   # move one package to its newest allowed
#   bash scripts/lock.sh --upgrade  # move everything to the newest allowed releases
#
# Resolved with uv for CPython 3.11 (the version CI runs), all extras included, so
# `pip install -c requirements.lock -e '.[test]'` gets the tested set everywhere. Commit
# the lock together with the pyproject.toml change that needed it, after `.ci/run` passes.
set -euo pipefail
cd "$(dirname "$0")/.."
if command -v uv >/dev/null 2>&1; then
  UV=uv
elif [ -x .venv/bin/uv ]; then
  UV=.venv/bin/uv
else
  python3 -m pip install -q --user uv >/dev/null
  UV="python3 -m uv"
fi
$UV pip compile pyproject.toml --all-extras --python-version 3.11 \
  --no-header --annotation-style line -o requirements.lock "$@"
sed -i '1i # auvcover: tested dependency set; refresh with `bash scripts/lock.sh` (docs/design.md)' requirements.lock
echo "wrote requirements.lock ($(grep -c '==' requirements.lock) pins)"
