# Leafwind environment: `source ros_ws/setup.bash` in any new shell.
# Activates the project's venv (ROS 2 Jazzy from PyPI wheels), sources the colcon
# workspace, and sets the ROS variables the wheels do not set themselves.
# On a machine with a real ROS 2 Jazzy, source /opt/ros/jazzy/setup.bash and
# ros_ws/install/setup.bash instead (see README, "On a real ROS 2 install").

_lw_ws="$(cd "$(dirname "${BASH_SOURCE[0]:-$0}")" && pwd)"
_lw_root="$(dirname "$_lw_ws")"
_lw_venv="${LEAFWIND_VENV:-$_lw_root/.venv}"

if [ ! -x "$_lw_venv/bin/python" ] || [ ! -f "$_lw_ws/install/setup.bash" ]; then
  echo "leafwind: not set up yet; run ./leafwind setup in $_lw_root first" >&2
else
  # shellcheck disable=SC1091
  VIRTUAL_ENV_DISABLE_PROMPT="${VIRTUAL_ENV_DISABLE_PROMPT:-1}" source "$_lw_venv/bin/activate"
  # The wheels install their ament index into the venv prefix but do not export it.
  case ":${AMENT_PREFIX_PATH:-}:" in
    *":$_lw_venv:"*) ;;
    *) export AMENT_PREFIX_PATH="$_lw_venv${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}" ;;
  esac
  # shellcheck disable=SC1091
  source "$_lw_ws/install/setup.bash"
  export ROS_DISTRO="${ROS_DISTRO:-jazzy}"
  export ROS_VERSION=2 ROS_PYTHON_VERSION=3
  # rclpy does not pull an rmw in; the wheels ship FastDDS.
  export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
  # Discovery stays on this machine unless the user opens it (SUBNET for a lab network).
  export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
  export LEAFWIND_ROOT="$_lw_root"
  # Tab completion of the project's ros2 (written by ./leafwind setup; bash only).
  if [ -n "${BASH_VERSION:-}" ] && [ -f "$_lw_venv/etc/leafwind-ros2-completion.bash" ]; then
    # shellcheck disable=SC1091
    source "$_lw_venv/etc/leafwind-ros2-completion.bash"
  fi
fi
unset _lw_ws _lw_root _lw_venv
