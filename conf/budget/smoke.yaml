# @package _global_
# The whole protocol in well under 2 minutes (what the tests use): tiny stages, small batches.
budget:
  num_envs: 16
  stage1_frames: 1024
  stage2_episodes: 16
  test_episodes: 20
  checkpoint_interval: 1
algo:
  frames_per_batch: 512
  minibatch_size: 128
