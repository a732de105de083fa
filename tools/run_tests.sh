#!/usr/bin/env bash
# The whole test suite: lint (ROS Python conventions), then pytest over tests/ and every
# package's test/ against the built workspace. Run inside the environment (make test does).
set -uo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
status=0
echo "== lint: ruff (ament_flake8 / ament_pep257 conventions, ruff.toml)"
ruff check --quiet . || status=1
echo "== tests: pytest"
python3 -m pytest "$@"
rc=$?
[ $rc -eq 0 ] || status=$rc
exit $status
