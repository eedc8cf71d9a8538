# @package _global_
# Paper situation s3, with the voice reminder.
defaults:
  - override /scenario: s3
name: s3_inducement
env:
  inducement:
    enabled: true
curiosity:
  strength: 0.06           # [P] the paper's S3 curiosity strength
