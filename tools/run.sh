#!/usr/bin/env bash
# Run a command inside the project's environment: tools/run.sh rostest tf_node x.test
set -eo pipefail
cd "$(dirname "$0")/.."
# shellcheck disable=SC1091
source tools/env.sh
exec "$@"
