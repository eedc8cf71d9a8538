# Diagnostic variant of S3 (conf/scenario/s3.yaml): the target spawns 1.3 m before the door,
# facing it, where the scripted target of inducenav/evaluation/scripted.py calls,
# instead of at (-5, 0). Everything else is S3's. Asks whether the target learns to walk through
# the opening the blockers leave when it need not first find its way to the door. Used by
# results/diagnostics/README.md.
#
name: s3_at_door
n_agents: 3
room: [15.0, 15.0]
walls:                      # [x1, y1, x2, y2] (m)
  - [0.0, -7.5, 0.0, -0.6]  # wall below the door
  - [0.0, 0.6, 0.0, 7.5]    # wall above the door
agents:                     # spawn: [x, y, heading deg], goal: [x, y]
  - {spawn: [-1.3, 0.0, 0.0], goal: [5.0, 0.0]}      # 0 target (white), 1.3 m before the door
  - {spawn: [1.0, 0.5, -90.0], goal: [1.0, 0.5]}     # 1 blue: on its goal, facing purple
  - {spawn: [1.0, -0.5, 90.0], goal: [1.0, -0.5]}    # 2 purple: on its goal, facing blue
random_spawn:
  region: [-7.0, -7.0, 7.0, 7.0]
