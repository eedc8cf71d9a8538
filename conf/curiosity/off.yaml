# No curiosity stream: only the extrinsic reward. The other numbers are on.yaml's.
defaults:
  - "on"
  - _self_
enabled: false
