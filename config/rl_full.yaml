# Case study 3 in full (make rl): tf_node over ROS against Stable-Baselines3 2.9.2, TD3 and SAC, three seeds
# each, the same hyperparameters and environment-step budget. Schema: tf_node.studies.rl.study.StudyConfig.
seeds: [0, 1, 2]
frameworks: [ours, sb3]
results_dir: results/rl
work_dir: data/rl/full
tasks:
  husky_goal:
    env_steps: 15000
    eval_every: 2500
    eval_episodes: 20
    final_eval_episodes: 100
    actors: 2
    actor_exploration: [0.1, 0.2]
    algorithms: [td3, sac]
    hyper: {learning_rate: 0.001, batch_size: 128, hidden: [64, 64], learning_starts: 1000,
            exploration: 0.1}
  ur10_reach:
    env_steps: 12000
    eval_every: 2000
    eval_episodes: 20
    final_eval_episodes: 100
    actors: 2
    actor_exploration: [0.1, 0.2]
    algorithms: [td3, sac]
    hyper: {learning_rate: 0.001, batch_size: 128, hidden: [64, 64], learning_starts: 1000,
            exploration: 0.1}
