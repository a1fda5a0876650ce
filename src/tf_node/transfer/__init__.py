"""The transfer-function framework: decorators for user files, and the loader that keeps them running.

User files import only the decorators::

    from tf_node.transfer import world_state, supervisor, action, latest
"""
from tf_node.transfer.decorators import action, latest, supervisor, world_state

__all__ = ["world_state", "supervisor", "action", "latest"]
