#!/usr/bin/env bash
# Build the colcon workspace ros2_ws, rebuilding only the packages whose files changed since
# their last successful build (a content hash per package, kept under ros2_ws/install, so a
# deleted install tree rebuilds everything). Tests (each package's test/) are not part of the
# hash: they run from the source tree against the installed packages.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
quiet= plan=
case "${1:-}" in
  --quiet) quiet=1 ;;
  --plan) plan=1 ;;   # print what would be built or taken from the system, build nothing
esac
say() { [ -n "$quiet" ] || echo "$@" >&2; }

# One build at a time: processes started together (tests, a user's shells) must not run two
# colcon builds over the same tree. The lock is released when this script exits.
ws="${AMPSPHERE_WS:-$root/ros2_ws}"   # another workspace: for the tests of this script
mkdir -p "$ws/log"
exec 9>"$ws/log/.ampsphere-build.lock"
flock 9
# shellcheck disable=SC1091
source "$root/tools/env.sh"
hashdir="$ws/install/.ampsphere-hash"

pkg_hash() {
  (cd "$ws/src/$1" && find . -type f ! -path './test/*' ! -path '*/__pycache__/*' \
     ! -path '*/.pytest_cache/*' ! -name '*.pyc' -print0 | LC_ALL=C sort -z \
     | xargs -0 sha1sum | sha1sum | cut -d' ' -f1)
}

# Standard interface packages that have no wheel (tf2_msgs, simulation_interfaces) are kept in
# src/ as upstream's definitions; each is built only when no installed package of that name is
# on the prefix path outside this workspace, so that on a full ROS 2 install (or any underlay
# that has them) the system's package is used and nothing is shadowed. A copy this workspace
# built earlier, before such an underlay appeared, is removed from install/ (it would overlay).
FALLBACK_PACKAGES=(tf2_msgs simulation_interfaces)
installed_elsewhere() {  # installed_elsewhere PKG: print the prefix that has share/PKG, if any
  local prefix
  local IFS=:
  for prefix in ${AMENT_PREFIX_PATH:-}; do
    case "$prefix/" in "$ws/install/"* | "$root/ros2_ws/install/"*) continue ;; esac
    if [ -f "$prefix/share/$1/package.xml" ]; then echo "$prefix"; return 0; fi
  done
  return 1
}
declare -A from_system
for pkg in "${FALLBACK_PACKAGES[@]}"; do
  if prefix="$(installed_elsewhere "$pkg")"; then
    from_system[$pkg]="$prefix"
    if [ -n "$plan" ]; then
      echo "$pkg: installed in $prefix (not built)"
    elif [ -d "$ws/install/$pkg" ]; then
      say "build: $pkg is installed in $prefix; removing the workspace's own copy"
      rm -rf "${ws:?}/install/$pkg" "$hashdir/$pkg"
    fi
  fi
done

changed=()
declare -A hashes
for dir in "$ws"/src/*/; do
  pkg="$(basename "$dir")"
  [ -f "$dir/package.xml" ] || continue
  [ -n "${from_system[$pkg]:-}" ] && continue
  hashes[$pkg]="$(pkg_hash "$pkg")"
  if [ ! -d "$ws/install/$pkg" ] || [ "$(cat "$hashdir/$pkg" 2>/dev/null)" != "${hashes[$pkg]}" ]; then
    changed+=("$pkg")
  fi
done

if [ -n "$plan" ]; then
  for pkg in "${changed[@]}"; do echo "$pkg: build"; done
  exit 0
fi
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
