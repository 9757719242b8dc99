# Pure imitation: no task goal, no task reward.
name: none
