csv:
  enabled: true
