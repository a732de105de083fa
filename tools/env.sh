# shellcheck shell=bash
# The project's environment: the venv with ROS 2 Jazzy from PyPI, the built workspace, and the
# network-isolation defaults. Source it from bash (./ampsphere and the Makefile do):
#     source tools/env.sh
# Every variable the user has already set is honoured (only unset ones get a default).

_amp_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export AMPSPHERE_ROOT="$_amp_root"
_amp_venv="$_amp_root/.venv"

# -- Network isolation. Fast DDS by default multicasts discovery on every interface; LOCALHOST
#    keeps discovery and traffic on loopback. Override only deliberately.
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-0}"
export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
export ROS_DISTRO=jazzy ROS_VERSION=2 ROS_PYTHON_VERSION=3

# -- The venv (what `activate` does, without its prompt handling).
export VIRTUAL_ENV="$_amp_venv"
case ":$PATH:" in *":$_amp_venv/bin:"*) ;; *) export PATH="$_amp_venv/bin:$PATH" ;; esac
unset PYTHONHOME
# The project's ros2 (a subset of ros2cli: tools/shims/ros2) goes LAST on PATH, so that a real
# ros2cli on the user's PATH is always found first and never shadowed.
case ":$PATH:" in *":$_amp_root/tools/shims:"*) ;; *) export PATH="$PATH:$_amp_root/tools/shims" ;; esac

# -- ROS prefix: the wheels install share/, lib/, include/ under the venv prefix, which colcon
#    and ament must see as an underlay.
_amp_prepend() {  # _amp_prepend VAR DIR: put DIR first in the colon list VAR, once
  local cur="${!1:-}"
  case ":$cur:" in *":$2:"*) ;; *) export "$1=$2${cur:+:$cur}" ;; esac
}
_amp_prepend AMENT_PREFIX_PATH "$_amp_venv"
_amp_prepend CMAKE_PREFIX_PATH "$_amp_venv"

# -- Shared libraries. ros-wheels-bootstrapper (a .pth file) would re-execute every Python start
#    once to set LD_LIBRARY_PATH; setting the same directories here, and its guard variable,
#    spares that second start of every process.
_amp_pyver=""; for _amp_d in "$_amp_venv"/lib/python3.*/; do _amp_pyver="${_amp_d%/}"; _amp_pyver="${_amp_pyver##*/python}"; done
if [ -n "$_amp_pyver" ]; then
  for _amp_d in "$_amp_venv/lib/python$_amp_pyver/site-packages"/ros_*.libs; do
    [ -d "$_amp_d" ] && _amp_prepend LD_LIBRARY_PATH "$_amp_d"
  done
  _amp_prepend LD_LIBRARY_PATH "$_amp_venv/lib"
  export _ROS_WHEELS_BOOTSTRAP_COMPLETE=1
fi

# -- The built workspace (colcon's setup adds every package: PYTHONPATH, AMENT_PREFIX_PATH, ...).
if [ -f "$_amp_root/ros2_ws/install/setup.bash" ]; then
  case "$-" in *u*) _amp_nounset=1; set +u ;; *) _amp_nounset= ;; esac
  # shellcheck disable=SC1091
  source "$_amp_root/ros2_ws/install/setup.bash"
  [ -n "$_amp_nounset" ] && set -u
fi
unset _amp_root _amp_venv _amp_pyver _amp_d _amp_nounset
unset -f _amp_prepend
