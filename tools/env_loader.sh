#!/usr/bin/env bash
# roslaunch <machine env-loader="...">: runs a node's command on that host inside this checkout's environment.
# ROS_IP: the address of this host that routes to the master (ROS_MASTER_URI, set by roslaunch), so that the
# other hosts reach this host's nodes by an address rather than a hostname they may not resolve.
source "$(dirname "$(readlink -f "$0")")/env.sh"
master_host=$(echo "$ROS_MASTER_URI" | sed -E 's#^[a-z]+://([^:/]+).*#\1#')
export ROS_IP=${ROS_IP:-$(ip -o route get "$master_host" 2>/dev/null | sed -nE 's/.* src ([0-9.]+).*/\1/p')}
exec "$@"
