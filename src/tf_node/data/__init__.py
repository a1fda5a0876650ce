"""Data sets for the offline stage and the online evaluation: ``.npz`` files and rosbag recordings.

:mod:`tf_node.data.bags` reads bags through the node's own transfer functions (the same message-to-tensor
code the actors run online) into the arrays the offline stage trains on, with a cache of the result.
"""
