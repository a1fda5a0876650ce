"""Case study 3: deep RL in tf_node over ROS beside Stable-Baselines3 on the same tasks (``make rl``).

``study.py`` the study's typed config (tasks, their algorithms, the hyperparameters both frameworks get);
``sb3_run.py`` one SB3 seed on the gymnasium env; ``ours.py`` one tf_node seed through roslaunch;
``evaluate.py`` the held-out evaluation both share; ``report.py`` the aggregation over seeds and the tables
(summary.md); ``plots.py`` the figures; ``run_all.py`` every task, algorithm, seed and framework, and summary.json.
"""
