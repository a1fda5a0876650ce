# Source this (bash) to get the project's environment: the venv first on PATH and the catkin workspace.
_TF_NODE_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export PATH="$_TF_NODE_ROOT/.venv/bin:$PATH"
# shellcheck disable=SC1091
source "$_TF_NODE_ROOT/.catkin_ws/devel/setup.bash"
# No PYTHONPATH for src/: catkin_python_setup's devel-space tf_node/__init__.py joins src/tf_node with the
# generated tf_node.msg and tf_node.srv, so edits under src/ are live without a rebuild.
export ROS_PYTHON_VERSION=3
unset _TF_NODE_ROOT
