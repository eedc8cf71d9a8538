# @package _global_
# Paper situation s1, with the voice reminder.
defaults:
  - override /scenario: s1
name: s1_inducement
env:
  inducement:
    enabled: true
