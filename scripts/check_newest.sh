#!/usr/bin/env bash
# Newest-release smoke check: install the newest releases pyproject.toml allows (not the lock)
# into a temporary venv, run the demo and a fast subset of the tests, and list releases newer
# than the upper bounds.
#
#   bash scripts/check_newest.sh     # exit 0: the newest allowed set works; 1: it does not
#
# .ci/run calls it after the main suite and never fails on it: an upstream release must not
# turn CI red, but its WARNING block says what broke so that a bound or a fix lands on purpose.
set -uo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
tmp=$(mktemp -d "${TMPDIR:-/tmp}/auvcover-newest.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
log="$tmp/check.log"
fail=""

step() { # step NAME CMD...: run, keep the output, remember the first failure
  local name=$1
  shift
  if ! "$@" >>"$log" 2>&1; then
    [ -n "$fail" ] || fail=$name
    return 1
  fi
}

echo "== newest-release check (newest releases within pyproject.toml's bounds)"
step "venv" python3 -m venv "$tmp/venv"
py="$tmp/venv/bin/python"
[ -z "$fail" ] && step "install" "$py" -m pip install -q --upgrade -e "$root[test]"
if [ -z "$fail" ]; then
  # what differs from the lock: the releases this check is about
  "$py" - "$root/requirements.lock" <<'PYX'
import sys
from importlib.metadata import distributions
from packaging.utils import canonicalize_name
locked = {}
for line in open(sys.argv[1]):
    line = line.split("#")[0].split(";")[0].strip()
    if "==" in line:
        name, version = line.split("==")
        locked[canonicalize_name(name)] = version.strip()
moved = []
for d in distributions():
    name = canonicalize_name(d.metadata["Name"])
    if name in locked and locked[name] != d.version:
        moved.append(f"{name} {locked[name]} -> {d.version}")
print("   newer than the lock: " + (", ".join(sorted(moved)) if moved else "nothing (the lock is current)"))
PYX
  (cd "$tmp" && step "demo" env MPLBACKEND=Agg "$tmp/venv/bin/auvcover" demo -o "$tmp/demo" --quiet)
  step "tests" env MPLBACKEND=Agg "$py" -m pytest -q -x -p no:cacheprovider \
    tests/bathymetry tests/planning tests/config tests/recording tests/estimation tests/mapping \
    tests/test_cli_plan.py
fi
echo "== releases newer than the upper bounds"
"$py" "$root/scripts/newer_than_bounds.py" 2>/dev/null || python3 "$root/scripts/newer_than_bounds.py"
if [ -n "$fail" ]; then
  cat <<EOF2

##########################################################################################
# WARNING: the newest releases allowed by pyproject.toml FAIL at step '$fail'.
# A fresh 'pip install' without the lock gets this set. Bound the package that broke (or
# fix the code), then refresh the lock: bash scripts/lock.sh. Last lines of the check:
##########################################################################################
EOF2
  tail -n 25 "$log" | sed 's/^/#   /'
  echo "##########################################################################################"
  exit 1
fi
echo "== newest-release check passed (demo and fast tests on the newest allowed releases)"
