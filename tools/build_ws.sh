#!/usr/bin/env bash
# Build the colcon workspace ros2_ws, rebuilding only the packages whose files changed since
# their last successful build (a content hash per package, kept under ros2_ws/install, so a
# deleted install tree rebuilds everything). Tests (each package's test/) are not part of the
# hash: they run from the source tree against the installed packages.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
quiet=
[ "${1:-}" = --quiet ] && quiet=1
say() { [ -n "$quiet" ] || echo "$@" >&2; }

# One build at a time: processes started together (tests, a user's shells) must not run two
# colcon builds over the same tree. The lock is released when this script exits.
mkdir -p "$root/ros2_ws/log"
exec 9>"$root/ros2_ws/log/.ampsphere-build.lock"
flock 9
# shellcheck disable=SC1091
source "$root/tools/env.sh"
ws="$root/ros2_ws"
hashdir="$ws/install/.ampsphere-hash"

pkg_hash() {
  (cd "$ws/src/$1" && find . -type f ! -path './test/*' ! -path '*/__pycache__/*' \
     ! -path '*/.pytest_cache/*' ! -name '*.pyc' -print0 | LC_ALL=C sort -z \
     | xargs -0 sha1sum | sha1sum | cut -d' ' -f1)
}

changed=()
declare -A hashes
for dir in "$ws"/src/*/; do
  pkg="$(basename "$dir")"
  [ -f "$dir/package.xml" ] || continue
  hashes[$pkg]="$(pkg_hash "$pkg")"
  if [ ! -d "$ws/install/$pkg" ] || [ "$(cat "$hashdir/$pkg" 2>/dev/null)" != "${hashes[$pkg]}" ]; then
    changed+=("$pkg")
  fi
done

if [ ${#changed[@]} -eq 0 ]; then
  say "build: workspace up to date"
  exit 0
fi
echo "build: colcon build ${changed[*]}" >&2
cd "$ws"
if ! colcon build --packages-select "${changed[@]}" \
      --event-handlers console_direct- console_stderr- console_cohesion- console_start_end- \
        status- summary+ \
      --cmake-args -DBUILD_TESTING=OFF -DPython3_EXECUTABLE="$VIRTUAL_ENV/bin/python3" \
      >"$ws/log/ampsphere-build.out" 2>&1; then
  cat "$ws/log/ampsphere-build.out" >&2
  for pkg in "${changed[@]}"; do
    f="$ws/log/latest_build/$pkg/stderr.log"
    [ -s "$f" ] && { echo "---- $pkg stderr (last 40 lines) ----" >&2; tail -n 40 "$f" >&2; }
  done
  echo "build: FAILED (full logs in ros2_ws/log/latest_build)" >&2
  exit 1
fi
mkdir -p "$hashdir"
for pkg in "${changed[@]}"; do echo "${hashes[$pkg]}" >"$hashdir/$pkg"; done
say "build: done"
