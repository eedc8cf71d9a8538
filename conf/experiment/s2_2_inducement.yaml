# @package _global_
# Paper situation s2_2, with the voice reminder.
defaults:
  - override /scenario: s2_2
name: s2_2_inducement
env:
  inducement:
    enabled: true
