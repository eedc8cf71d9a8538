# Diagnostic variant of S3 (conf/scenario/s3.yaml): blue and purple stand 0.6 m apart instead of
# 0.35 m (centres at y = +-0.625), still less than the agent's 0.65 m depth, so the door stays
# impassable while both stay (and 0.575 m between their sides and the wall, as in s3); either
# alone still leaves a way past. Five forward steps of one of them to a collision instead of
# three. Used by results/README.md ("diagnostics/").
#
name: s3_wider
n_agents: 3
room: [15.0, 15.0]
walls:                      # [x1, y1, x2, y2] (m)
  - [0.0, -7.5, 0.0, -0.6]  # wall below the door
  - [0.0, 0.6, 0.0, 7.5]    # wall above the door
agents:                     # spawn: [x, y, heading deg], goal: [x, y]
  - {spawn: [-5.0, 0.0, 0.0], goal: [5.0, 0.0]}      # 0 target (white)
  - {spawn: [1.0, 0.625, -90.0], goal: [1.0, 0.625]}  # 1 blue: on its goal, facing purple
  - {spawn: [1.0, -0.625, 90.0], goal: [1.0, -0.625]} # 2 purple: on its goal, facing blue
random_spawn:
  region: [-7.0, -7.0, 7.0, 7.0]
