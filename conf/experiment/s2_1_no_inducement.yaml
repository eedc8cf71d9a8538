# @package _global_
# Paper situation s2_1, without inducement (the voice choice is masked).
defaults:
  - override /scenario: s2_1
name: s2_1_no_inducement
env:
  inducement:
    enabled: false
