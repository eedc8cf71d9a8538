# @package _global_
# The whole protocol in well under 2 minutes (what the tests use): tiny stages, small batches.
budget:
  num_envs: 8
  stage1_frames: 512
  stage2_episodes: 8
  test_episodes: 16
  checkpoint_interval: 1
  validation_episodes: 4
  validation_interval: 1
  validation_criterion: success
algo:
  frames_per_batch: 256
  minibatch_size: 64
