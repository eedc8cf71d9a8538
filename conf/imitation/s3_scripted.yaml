# S3's paper solution, scripted (inducenav.evaluation.scripted.s3_demonstrator): the target walks
# at the door, calls 1.3 m before it and walks on; blue and purple back away while called and
# return once it is past (converges at 6.9 s on the set spawn). The imitation weight falls to 0
# over stage 1, so stage 2 and the test are reinforcement learning alone.  [A: not in the paper]
defaults:
  - "off"
  - _self_

enabled: true
steps: ${budget.stage1_frames}
