# Example sweep, small enough for a 2-core laptop: PPO and SAC x 3 seeds on WIGHeight-v0.
#   python train.py sweep --config sweeps/example.yml
#   python eval.py --sweep runs/sweeps/example
# Format: docs/sweeps.md. Budgets here are far too short to learn the task well.
name: example
# storage: runs/sweeps/example   # default; on a cluster a path every node sees
tasks: [WIGHeight-v0]
algos: [ppo, sac]
seeds: [0, 1, 2]
budget:
  timesteps: {ppo: 16384, sac: 3000}   # env steps per trial
  # time_budget_s: 3600                # optional: Tune stops the whole sweep after this
n_envs: {ppo: 8, sac: 1}
vec_env: native
checkpoint_freq: 2048
eval_freq: 100000          # > budget: no periodic evaluation during training
n_eval_episodes: 2
num_cpus: 2                # local Ray; ignored with --address
cpus_per_trial: 1
max_failures: 2            # Tune retries a failed trial; it resumes from its checkpoint
# variants:                # optional hyperparameter overrides (x tasks x algos x seeds)
#   - name: default
#   - name: lr1e-3
#     algos: [ppo]
#     hyperparams: {learning_rate: 0.001}
