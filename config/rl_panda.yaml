# The Panda reaching study (issue #26, make rl-panda): a robot nobody here wrote, pybullet_data's Franka Panda
# in the generic bullet world, learning from reward in tf_node over ROS (its arm_controller's topics and the
# TFs of transfer_functions/rl_panda_reach.py only) beside Stable-Baselines3 2.9.2 on the same task's
# gymnasium env (tf_node.envs.PandaReachEnv), three seeds each, the same hyperparameters and step budget.
# Schema: tf_node.studies.rl.study.StudyConfig.
seeds: [0, 1, 2]
frameworks: [ours, sb3]
results_dir: results/rl_panda
work_dir: data/rl/panda
tasks:
  panda_reach:
    env_steps: 12000
    eval_every: 2000
    eval_episodes: 20
    final_eval_episodes: 100
    actors: 2
    actor_exploration: [0.1, 0.2]
    algorithms: [td3]
    hyper: {learning_rate: 0.001, batch_size: 128, hidden: [64, 64], learning_starts: 1000,
            exploration: 0.1}
