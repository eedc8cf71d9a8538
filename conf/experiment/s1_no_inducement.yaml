# @package _global_
# Paper situation s1, without inducement (the voice choice is masked).
defaults:
  - override /scenario: s1
name: s1_no_inducement
env:
  inducement:
    enabled: false
