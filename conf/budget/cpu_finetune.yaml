# @package _global_
# `budget=cpu` with a long set-spawn stage: the same 245,760 random-spawn env-steps (stage 1), then
# 1,792 set-spawn episodes (stage 2: 28 per environment, 537,600 env-steps; 60% of the paper's
# 3,000) instead of 128. 7.6-16.5 minutes per run on the 2-core Intel Xeon (AMX: bfloat16 matmuls),
# inside the study's 20-minute ceiling; 24-46 minutes on a 2-core AVX2-only AMD EPYC (float32).
# With it S1 comes close to the paper (98% success, 8.5 s without inducement, 10.1 s with it) and
# S2-1 without inducement learns its upper detour in seed 0 (65%; 0% in seed 1);
# at `budget=cpu` S1 reached 51% / 33% and every walled situation 0% (results/paper-study-finetune/).  [A]
defaults:
  - cpu
  - _self_

budget:
  stage2_episodes: 1792
