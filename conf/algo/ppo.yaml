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
# Start low: Adam's first steps move every weight by the full lr whatever the gradient, and at 1e-5 the first
# update of humanoid walk overshot to KL 0.32 (16x the target); from 1e-6 the rule reaches ~2e-5 within iteration 1.
actor_lr: 1.0e-6
actor_lr_min: 1.0e-7
actor_lr_max: 1.0e-3
critic_lr: 1.0e-3
adam_eps: 1.0e-5
num_epochs: 3  # passes over each batch; 3 keeps the CPU update at ~1/3 of an iteration
num_minibatches: 4  # minibatch = num_envs * steps_per_env / num_minibatches
max_grad_norm: 1.0  # separately for actor and critic
# KL of the Gaussian policy per minibatch against the policy that collected the batch. PPO's clip (0.2) acts on the
# ratio, whose log has a spread of ~sqrt(2 KL) whatever the std: KL 0.02 gives a clip fraction of 0.2-0.3, PPO's
# usual range; session 4's 0.3 gave 0.5-0.8 (most samples then carry no gradient). Humanoid walk, CPU defaults,
# iterations 1-6: KL 0.022-0.031, clip fraction 0.23-0.30 (benchmarks/CPU.md).
desired_kl: 0.02  # per minibatch: actor lr /1.5 when KL > 2x this, x1.5 when KL < 1/2 of it; null = fixed actor_lr
actor_hidden: [1024, 512]  # paper
critic_hidden: [1024, 512]  # paper
# std of the Gaussian policy in normalised action units ([-1, 1] spans 4x each joint's range, so 0.01 is ~0.05 rad
# on the chest). With the residual action (env.residual_action) the noise mostly knocks an already tracking policy
# over; humanoid walk on the CPU, per sample (benchmarks/CPU.md): after 307k samples std 0.03 / 0.02 / 0.01 gave
# episode length 43 / 49 / 53 and reward 0.43 / 0.52 / 0.60 per step. Session 2's absolute action did best at 0.03
# (0.05 and 0.1 were worse). Paper: 0.05.
action_std: 0.01
learn_std: false  # paper: fixed std
# Last actor layer weights ~ U(-x, x). 0: the untrained residual policy plays exactly the reference action. Even
# 0.01 gave offsets of many stds once the observations were normalised: the first batch's reward fell 0.50 -> 0.23.
actor_out_init: 0.0
obs_norm_clip: 5.0  # clamp normalised observations at +-5 std
obs_norm_min_std: 0.01
obs_norm_freeze_samples: null  # stop updating the normaliser after this many samples (null: never)
# Hidden layers in bfloat16 autocast, output layers in float32 (MixedPrecisionMLP): float32 | bfloat16 | auto
# (auto: bfloat16 on CPUs with AMX / AVX512-BF16, where it halves the update's time at equal learning per sample
# (benchmarks/CPU.md); float32 on other CPUs, which emulate it, and on CUDA, where it is not measured yet).
hidden_precision: auto
