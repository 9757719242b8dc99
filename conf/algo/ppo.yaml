# PPO as in DeepMimic (Peng et al. 2018, sec. 6 and appendix), with Adam instead of the paper's SGD.
name: ppo
gamma: 0.95  # paper
lmbda: 0.95  # paper, for TD(lambda) / GAE
estimator: gae  # gae | td_lambda (same value targets; GAE also gives the advantages directly)
clip_epsilon: 0.2  # paper
entropy_coeff: 0.0  # the paper uses a fixed exploration std, so no entropy bonus
critic_coeff: 1.0
loss_critic_type: l2
normalize_advantage: true  # per minibatch
# The paper trains the policy with SGD + momentum 0.9 at 5e-5 and the value function at 1e-2. With Adam, steps
# are scale-free, and with the paper's small fixed std (0.05) the policy is very sensitive: on the humanoid walk
# one Adam step of 1e-5 moved the policy by KL ~0.025 and one of 1e-4 by KL ~1.3 (measured). So the actor lr is
# adapted to a KL target (desired_kl, rsl_rl's rule) within [actor_lr_min, actor_lr_max]; actor_lr is its start.
actor_lr: 1.0e-5
actor_lr_min: 1.0e-7
actor_lr_max: 1.0e-3
critic_lr: 1.0e-3
adam_eps: 1.0e-5
num_epochs: 3  # passes over each batch; 3 keeps the CPU update at ~1/3 of an iteration
num_minibatches: 4  # minibatch = num_envs * steps_per_env / num_minibatches
max_grad_norm: 1.0  # separately for actor and critic
# desired_kl 0.3, not rsl_rl's 0.01: a KL is measured in units of the std, and with std 0.01 a KL of 0.03 over the
# humanoid's 36 action dimensions lets the mean move only ~4% of a std per minibatch. Humanoid walk, CPU, per sample
# (benchmarks/CPU.md), training episode length after 154k samples at 0.03 / 0.1 / 0.3 / 1.0: 46.6 / 50.1 / 53.6 / 56.9;
# after 307k: 51.5 at 0.03, 64.2 at 0.3. A fixed actor lr of 1e-4 broke the policy at once (reward 0.44 -> 0.12).
desired_kl: 0.3  # per minibatch: actor lr /1.5 when KL > 2x this, x1.5 when KL < 1/2 of it; null = fixed actor_lr
actor_hidden: [1024, 512]  # paper
critic_hidden: [1024, 512]  # paper
# std of the Gaussian policy in normalised action units ([-1, 1] spans 4x each joint's range, so 0.01 is ~0.05 rad
# on the chest). With the residual action (env.residual_action) the noise mostly knocks an already tracking policy
# over; humanoid walk on the CPU, per sample (benchmarks/CPU.md): after 307k samples std 0.03 / 0.02 / 0.01 gave
# episode length 43 / 49 / 53 and reward 0.43 / 0.52 / 0.60 per step. Session 2's absolute action did best at 0.03
# (0.05 and 0.1 were worse). Paper: 0.05.
action_std: 0.01
learn_std: false  # paper: fixed std
actor_out_init: 0.01  # last actor layer weights ~ U(-0.01, 0.01): initial actions near 0
obs_norm_clip: 5.0  # clamp normalised observations at +-5 std
obs_norm_min_std: 0.01
obs_norm_freeze_samples: null  # stop updating the normaliser after this many samples (null: never)
# Hidden layers in bfloat16 autocast, output layers in float32 (MixedPrecisionMLP): float32 | bfloat16 | auto
# (auto: bfloat16 on CPUs with AMX / AVX512-BF16, where it halves the update's time at equal learning per sample
# (benchmarks/CPU.md); float32 on other CPUs, which emulate it, and on CUDA, where it is not measured yet).
hidden_precision: auto
