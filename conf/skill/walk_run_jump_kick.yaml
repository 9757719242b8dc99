# Four humanoid skills for one policy (task=skill_selector): two gaits, a ballistic skill and a one-legged strike.
# Picked among the clips that share DeepMimic's early-termination bodies (the character's), since one skill config
# has one list; the getups, crawl and cartwheel each have their own.
#   python scripts/train.py skill=walk_run_jump_kick task=skill_selector
name: walk_run_jump_kick  # a label: the clips below are what it trains on
clips: [walk, run, jump, kick]  # skills of the character (its skills: table), in the one-hot's order
# bodies whose ground contact ends an episode ([]: none; null: the character's); DeepMimic: the character's for all four
fall_contact_bodies: null
