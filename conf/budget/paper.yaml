# @package _global_
# The paper's budget: 45 M Unity steps at 60 Hz (25,000 episodes of 30 s) on random spawns,
# 3,000 episodes on the set spawn, 1,000 test episodes. At our 10 Hz decisions 25,000
# episodes are 7.5 M env-steps.
budget:
  num_envs: 128               # [A]
  stage1_frames: 7500000      # [P] 25,000 random-spawn episodes (of 300 decisions at our [A] 10 Hz)
  stage2_episodes: 3000       # [P]
  test_episodes: 1000         # [P]
  checkpoint_interval: 20
  validation_episodes: 100    # [A] not in the paper (it keeps the last policy)
  validation_interval: 20     # [A]
  validation_criterion: success   # [A]
