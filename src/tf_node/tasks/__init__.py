"""RL tasks on the bullet worlds, ROS-free: observation, reward, episode end and the next episode's set-up.

One implementation, two faces: the RL transfer functions (``transfer_functions/rl_*.py``) call a task on the
messages tf_node receives over ROS, and the gymnasium environments (:mod:`tf_node.envs`) call the same task
on the ROS-free world directly, so tf_node and Stable-Baselines3 learn exactly the same problem.
"""
