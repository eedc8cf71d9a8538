# @package _global_
# `budget=cpu` with a long set-spawn stage: the same 245,760 random-spawn env-steps (stage 1), then
# 1,792 set-spawn episodes (stage 2: 28 per environment, 537,600 env-steps; 60% of the paper's
# 3,000) instead of 128. At `budget=cpu` every walled situation tests at 0% (results/paper-study/);
# S2-1 without inducement learns its upper detour from this stage (65% success, seed 0) in 13.5
# minutes on the 2-core machine, inside the study's 20-minute ceiling (results/paper-study-finetune/).  [A]
defaults:
  - cpu
  - _self_

budget:
  stage2_episodes: 1792
