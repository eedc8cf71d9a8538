tensorboard:
  enabled: true
