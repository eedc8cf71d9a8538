# No logger (the run folder still gets its results and checkpoints).
