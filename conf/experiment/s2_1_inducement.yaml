# @package _global_
# Paper situation s2_1, with the voice reminder.
defaults:
  - override /scenario: s2_1
name: s2_1_inducement
env:
  inducement:
    enabled: true
