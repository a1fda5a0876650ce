# The tiny version of case study 3 that make test runs (test/unit/test_rl_study_tiny.py): one seed, a few
# hundred steps of each framework and algorithm (TD3, SAC) on the UR10 task, through the same code as make rl.
seeds: [0]
frameworks: [ours, sb3]
results_dir: data/rl/test/results
work_dir: data/rl/test
tasks:
  ur10_reach:
    env_steps: 600
    eval_every: 300
    eval_episodes: 3
    final_eval_episodes: 5
    actors: 2
    timeout_s: 300
    algorithms: [td3, sac]
    hyper: {learning_starts: 200, batch_size: 32, hidden: [32, 32]}
