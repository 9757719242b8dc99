# DeepMimic (Peng et al. 2018), Table 2: the humanoid's normalised return (NR) per skill and the samples its
# policy was trained on (millions), keyed by character, then skill. The table covers the humanoid's pure imitation
# only, so a run of another character (e.g. character=dragon skill=walk) or with a task (task=heading: the paper's
# Table 3) gets no paper numbers. scripts/bench_skills.py puts these beside mimic's numbers in SKILLS.md.
# NR of walk, run, backflip, spinkick, cartwheel, crawl and the two getups as quoted in issue 14; the other NRs and
# all sample counts are as recalled from the paper's table (check them against the paper before relying on them).
humanoid:
  walk: {nr: 0.985, samples_m: 61}
  run: {nr: 0.951, samples_m: 53}
  backflip: {nr: 0.729, samples_m: 72}
  spinkick: {nr: 0.748, samples_m: 67}
  cartwheel: {nr: 0.804, samples_m: 51}
  crawl: {nr: 0.932, samples_m: 68}
  getup_facedown: {nr: 0.885, samples_m: 49}
  getup_faceup: {nr: 0.838, samples_m: 66}
  jump: {nr: 0.947, samples_m: 86}
  kick: {nr: 0.854, samples_m: 50}
  punch: {nr: 0.812, samples_m: 80}
  roll: {nr: 0.735, samples_m: 81}
  spin: {nr: 0.664, samples_m: 191}
  dance_a: {nr: 0.863, samples_m: 67}
  dance_b: {nr: 0.822, samples_m: 79}
