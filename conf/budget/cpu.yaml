# @package _global_
# Sized for a 2-core machine: at most about 20 minutes per experiment.  [A]
budget:
  num_envs: 64
  stage1_frames: 400000       # env-steps on random spawns (about 1,300 episodes of 30 s)
  stage2_episodes: 300        # episodes on the set spawn
  test_episodes: 1000         # [P]
  checkpoint_interval: 10
