"""Case study 3: deep RL in tf_node over ROS beside Stable-Baselines3 on the same tasks (``make rl``).

``study.py`` the study's typed config; ``tasks.py`` which env, TF config and launch each task uses;
``sb3_run.py`` one SB3 seed on the gymnasium env; ``ours.py`` one tf_node seed through roslaunch;
``evaluate.py`` the held-out evaluation both share; ``plots.py`` and ``run_all.py`` the figures and summary.
"""
