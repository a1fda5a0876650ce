# Source this (bash) to get the project's environment: the venv first on PATH and the catkin workspace.
_TF_NODE_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export PATH="$_TF_NODE_ROOT/.venv/bin:$PATH"
# catkin's setup.sh hands "$@" to _setup_util.py (which takes --extend and --local, and stops at any other
# option), and a sourced file sees its caller's arguments: `tools/run.sh cmd --help`, a script sourcing this
# with arguments of its own, roslaunch's env-loader. Sourced inside a function called without arguments, it
# sees none (issue #28, item 13); what it exports is global all the same.
_tf_node_source_catkin() {
  # shellcheck disable=SC1091
  source "$_TF_NODE_ROOT/.catkin_ws/devel/setup.bash"
}
_tf_node_source_catkin
unset -f _tf_node_source_catkin
# No PYTHONPATH for src/: catkin_python_setup's devel-space tf_node/__init__.py joins src/tf_node with the
# generated tf_node.msg and tf_node.srv, so edits under src/ are live without a rebuild.
export ROS_PYTHON_VERSION=3
unset _TF_NODE_ROOT
