"""The transfer-function framework: decorators for user files, and what runs those files: one file
loaded (``loader``), a node's files kept running and wired (``manager``), one actor's calls of them
(``calls``) and the checks of what they return (``checks``).

User files import only the decorators (and, for RL, the two ways an episode ends)::

    from tf_node.transfer import world_state, supervisor, action, latest
    from tf_node.transfer import reward, episode_end, episode_reset, terminal, time_limit
    from tf_node.transfer import recorded_action   # training from bags: the recorded command as the action
"""
from tf_node.core.episodes import terminal, time_limit
from tf_node.transfer.decorators import (action, episode_end, episode_reset, latest, recorded_action, reward,
                                         supervisor, world_state)

__all__ = ["world_state", "supervisor", "action", "latest", "reward", "episode_end", "episode_reset",
           "recorded_action", "terminal", "time_limit"]
