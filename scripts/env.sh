# shellcheck shell=bash
# Source this file (bash) to use the built workspace:
#   source scripts/env.sh
# It activates <repo>/.venv and sources install/setup.bash (and /opt/ros/jazzy/setup.bash
# first when COSMOS_USE_SYSTEM_ROS=1). Run scripts/setup once before.

if [ -n "${BASH_VERSION:-}" ]; then
  _cosmos_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
else
  echo "scripts/env.sh: source it from bash" >&2
  return 1
fi

if [ ! -f "$_cosmos_root/.venv/bin/activate" ] || [ ! -f "$_cosmos_root/install/setup.bash" ]; then
  echo "scripts/env.sh: workspace not set up; run $_cosmos_root/scripts/setup" >&2
  unset _cosmos_root
  return 1
fi

# ROS and venv scripts read unset variables: lift `set -u` while sourcing them.
case $- in *u*) _cosmos_had_u=1; set +u ;; *) _cosmos_had_u=0 ;; esac

if [ "${COSMOS_USE_SYSTEM_ROS:-0}" = 1 ] && [ -f /opt/ros/jazzy/setup.bash ]; then
  # shellcheck disable=SC1091
  source /opt/ros/jazzy/setup.bash
fi
# shellcheck disable=SC1091
source "$_cosmos_root/.venv/bin/activate"
# shellcheck disable=SC1091
source "$_cosmos_root/install/setup.bash"

# Only nodes on this machine talk to each other (nothing leaves the host), over UDP on the
# loopback interface without Fast DDS's shared-memory transport, unless told otherwise:
# after a node process was killed, publishing to it over shared memory blocked the
# simulator for 1 s and more (docs/safety.md, 'Kill and restart'). rmw_fastrtps replaces the profile's
# transports when ROS_AUTOMATIC_DISCOVERY_RANGE is LOCALHOST, hence SUBNET with a profile
# that only has the loopback interface.
if [ -z "${FASTRTPS_DEFAULT_PROFILES_FILE:-}" ] && [ -z "${ROS_AUTOMATIC_DISCOVERY_RANGE:-}" ]; then
  export FASTRTPS_DEFAULT_PROFILES_FILE="$_cosmos_root/config/fastdds_udp_localhost.xml"
  export ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET
fi

if [ "$_cosmos_had_u" = 1 ]; then set -u; fi
unset _cosmos_root _cosmos_had_u
