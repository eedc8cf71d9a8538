# @package _global_
# Paper S1 "ideal": trained on the set spawn for the whole budget (the lower bound of arrival
# times), without inducement as the paper's ideal movement needs none.  [A: inducement off]
defaults:
  - override /scenario: s1
name: s1_ideal
env:
  inducement:
    enabled: false
protocol:
  stage1_spawn: set
