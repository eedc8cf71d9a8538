# @package _global_
# Paper situation s3, without inducement (the voice choice is masked).
defaults:
  - override /scenario: s3
name: s3_no_inducement
env:
  inducement:
    enabled: false
curiosity:
  strength: 0.06           # [P] the paper's S3 curiosity strength
