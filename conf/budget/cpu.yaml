# @package _global_
# Sized for a 2-core machine: the whole paper study (17 runs, benchmarks/paper_study.py) took 57
# minutes of runs there, 1.8-7.4 minutes per experiment (bfloat16 matmuls, curiosity on; the
# host's speed varied ~2x). That is ~1.6% of the paper's training: see README.  [A]
budget:
  num_envs: 64
  stage1_frames: 122880       # env-steps on random spawns (60 iterations of 2,048; ~400 episodes)
  stage2_episodes: 128        # episodes on the set spawn (two per environment)
  test_episodes: 1000         # [P]
  checkpoint_interval: 10
