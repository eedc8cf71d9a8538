# @package _global_
# The paper's budget: 45 M Unity steps at 60 Hz (25,000 episodes of 30 s) on random spawns,
# 3,000 episodes on the set spawn, 1,000 test episodes. At our 10 Hz decisions 25,000
# episodes are 7.5 M env-steps.
budget:
  num_envs: 128
  stage1_frames: 7500000
  stage2_episodes: 3000
  test_episodes: 1000
  checkpoint_interval: 20
  validation_episodes: 100
  validation_interval: 20
  validation_criterion: success
