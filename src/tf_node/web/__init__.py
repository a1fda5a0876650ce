"""The NRP-style page for one running tf_node: TF editor with error markers, controls, live plots, the world
(camera, top view), the log. ROS-free but for :mod:`tf_node.web.node`; the page talks to tf_node through the
services and topics any user has (docs/web.md)."""
