"""tf_node: a ROS node hosting a PyTorch multi actor-learner system, wired by transfer functions.

The generated ``tf_node.msg`` and ``tf_node.srv`` live in the catkin devel space; extending ``__path__``
finds them whichever ``tf_node`` folder comes first on ``sys.path`` (a spawned learner process inherits a
path with this source folder in front).
"""
from pkgutil import extend_path

__path__ = extend_path(__path__, __name__)
