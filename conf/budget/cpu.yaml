# @package _global_
# Sized for a 2-core machine: the 17-run paper study (benchmarks/paper_study.py) took 64-67 minutes
# of runs there, 2.8-4.9 minutes each (92 minutes, 3.4-6.8 each, on a slower host in session 5);
# ~3% of the paper's training (see README).  [A]
budget:
  num_envs: 64
  stage1_frames: 245760       # env-steps on random spawns (120 iterations of 2,048; ~800 episodes)
  stage2_episodes: 128        # episodes on the set spawn (two per environment)
  test_episodes: 1000         # [P]
  checkpoint_interval: 10
  validation_episodes: 100    # stage 2's held-out episodes: the policy that does best on them is kept in stage2/best/  [A]
  validation_interval: 10     # iterations between validations, and one at the end (27 in a cpu_finetune stage 2)
  validation_criterion: success   # what the kept policy does best at: success | safe_success (converged, nothing crashed in the episode)  [A]
# At this budget the paper's sparse rewards teach nothing (results/paper-study-sparse/: 0%
# success in all nine experiments); a potential-based progress reward (0.1 per metre gained
# towards the goal; it sums to 0.1 x (first - last distance) over an episode, so it cannot be
# farmed) is what lets five agents learn to walk to their goals (S1: 0% -> 86% at 122,880
# env-steps). The paper's budget keeps the paper's rewards.  [A]
# Distance is measured along the shortest way around the walls (geodesic): in a straight line a
# goal behind a wall pays for walking into it, which kept the agents of S2 and S3 away from the
# corridor and the door (results/paper-study-euclidean/). In S1 (no walls) the two are the same.  [A]
env:
  rewards:
    goal_progress_per_metre: 0.1
    progress_distance: geodesic
