# S3 "convergence (passage blocked by two other agents)" (paper Fig. 3d; our reconstruction,
# ENV_SPEC [A]).
#
# A wall across the room at x = 0 with a single door 1.2 m wide (y in [-0.6, 0.6]). The target
# (agent 0) spawns on the left at (-5, 0) and its goal is on the right at (5, 0), so it must
# pass through the door. Blue (agent 1) and purple (agent 2) stand on their goals just in front
# of the door on the right, at (1.0, +-0.5), facing each other (like two people talking): they
# leave 0.35 m between them and 0.575 m between their sides and the wall beside the door, both
# less than the agent's 0.65 m depth, so the door is impassable while both stay; either one
# alone leaves a way past (0.96 m between its corner and the opposite door jamb).
#
#   +-----------------+-----------------+
#   |                 |                 |
#   |                 |                 |
#   |   0s           door 1v        0g  |   1 faces down, 2 faces up
#   |                    2^             |
#   |                 |                 |
#   +-----------------+-----------------+
name: s3
n_agents: 3
room: [15.0, 15.0]
walls:                      # [x1, y1, x2, y2] (m)
  - [0.0, -7.5, 0.0, -0.6]  # wall below the door
  - [0.0, 0.6, 0.0, 7.5]    # wall above the door
agents:                     # spawn: [x, y, heading deg], goal: [x, y]
  - {spawn: [-5.0, 0.0, 0.0], goal: [5.0, 0.0]}      # 0 target (white)
  - {spawn: [1.0, 0.5, -90.0], goal: [1.0, 0.5]}     # 1 blue: on its goal, facing purple
  - {spawn: [1.0, -0.5, 90.0], goal: [1.0, -0.5]}    # 2 purple: on its goal, facing blue
random_spawn:
  region: [-7.0, -7.0, 7.0, 7.0]
