# S2-1 "small detours (similar path distances)" (paper Fig. 3b; our reconstruction, ENV_SPEC [A]).
#
# The target (agent 0) spawns on the left at (-6, 0) and its goal is on the right at (6, 0).
# A block of walls in the middle of the room leaves three routes from left to right:
#   - central: a corridor 2 m wide (y in [-1, 1], x in [-2.5, 2.5]); blue (agent 1) stands on
#     its own goal at (0, 0) in the middle of it, facing the target, leaving 0.575 m on either
#     side, less than the agent's 0.65 m depth, so the corridor is blocked while blue stays;
#   - upper: over the corridor's upper wall, about 1.05x the central length; agents 2-4 spawn
#     and have their goals there, above the corridor, and their straight paths all cross at
#     (0.5, 4), so they must get past each other;
#   - lower: under a U of walls hanging from the corridor (x = +-2.5 down to y = -5.5), through
#     the 2 m gap along the bottom wall, about 1.6x the central length.
#
#   +-----------------------------------+
#   |          3g      4s     2g        |   upper route (agents 2-4 cross here)
#   |          2s      4g     3s        |
#   |            ------------           |   y = 1
#   | 0s           1(blue)          0g  |   central corridor, blocked by blue
#   |            ------------           |   y = -1
#   |            |          |           |
#   |            |          |           |   y = -5.5
#   |                                   |   lower route (long)
#   +-----------------------------------+
name: s2_1
n_agents: 5                 # [P]
room: [15.0, 15.0]
walls:                        # [x1, y1, x2, y2] (m)
  - [-2.5, 1.0, 2.5, 1.0]     # corridor, upper wall
  - [-2.5, -1.0, 2.5, -1.0]   # corridor, lower wall
  - [-2.5, -1.0, -2.5, -5.5]  # lower block, left side
  - [2.5, -1.0, 2.5, -5.5]    # lower block, right side
agents:                       # spawn: [x, y, heading deg], goal: [x, y]
  - {spawn: [-6.0, 0.0, 0.0], goal: [6.0, 0.0]}          # 0 target (white)
  - {spawn: [0.0, 0.0, 180.0], goal: [0.0, 0.0]}         # 1 blue: on its goal, in the corridor
  - {spawn: [-1.5, 3.0, 26.5651], goal: [2.5, 5.0]}      # 2 purple: upper group
  - {spawn: [2.5, 3.0, 153.4349], goal: [-1.5, 5.0]}     # 3 upper group
  - {spawn: [0.5, 6.0, -90.0], goal: [0.5, 2.2]}         # 4 upper group
random_spawn:
  region: [-7.0, -7.0, 7.0, 7.0]
