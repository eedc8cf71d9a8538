# @package _global_
# Paper situation s2_2, without inducement (the voice choice is masked).
defaults:
  - override /scenario: s2_2
name: s2_2_no_inducement
env:
  inducement:
    enabled: false
