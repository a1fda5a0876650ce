# Case study 3 in full (make rl): tf_node over ROS against Stable-Baselines3 2.9.2, TD3 and SAC, three seeds
# each, the same hyperparameters and environment-step budget. Schema: tf_node.studies.rl.study.StudyConfig.
# SAC: a fixed temperature of 0.005 (SB3's ent_coef=0.005), not SB3's 'auto' from 1.0. At 1.0 the entropy bonus
# (~1.3 a step) dwarfs these rewards (at most ~0.2-0.5 a step) and lifts the critics' value of every
# non-terminal state; arrival is terminal, so it looks worse than staying out, and both frameworks learned to
# come near the goal and not arrive. 0.005 keeps the whole bonus (alpha * max entropy / (1 - gamma), 0.7 Husky, 1.0 UR10) below
# an arrival's return (~3-4); 0.02 still failed on the UR10 (issue #29, docs/rl.md "SAC's temperature").
# TD3 reads none of the temperature keys.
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
            exploration: 0.1, initial_temperature: 0.005, learn_temperature: false}
  ur10_reach:
    env_steps: 12000
    eval_every: 2000
    eval_episodes: 20
    final_eval_episodes: 100
    actors: 2
    actor_exploration: [0.1, 0.2]
    algorithms: [td3, sac]
    hyper: {learning_rate: 0.001, batch_size: 128, hidden: [64, 64], learning_starts: 1000,
            exploration: 0.1, initial_temperature: 0.005, learn_temperature: false}
