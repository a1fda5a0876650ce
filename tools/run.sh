#!/usr/bin/env bash
# Run a command inside the project's environment: tools/run.sh rostest tf_node x.test
# The command's arguments are never seen by the environment's set-up (tools/env.sh: catkin's setup.bash
# would take --extend, --local, --help and the like as its own).
set -eo pipefail
cd "$(dirname "$0")/.."
command=("$@")
set --
# shellcheck disable=SC1091
source tools/env.sh
exec "${command[@]}"
