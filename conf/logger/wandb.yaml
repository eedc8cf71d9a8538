wandb:
  project: inducenav
  mode: offline             # no account and no network needed; online for users who have one
