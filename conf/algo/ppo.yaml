# PPO as in DeepMimic (Peng et al. 2018, sec. 6 and appendix), with Adam instead of the paper's SGD. Its
# hyper-parameters are the defaults of mimic.config.PPOCfg (one line of meaning each); why they have the values
# they have: benchmarks/CPU.md, "Config choices and their measurements".
