# S2-2 "large detours (divergent path distances)" (paper Fig. 3c; our reconstruction, ENV_SPEC [A]).
#
# s2_1 with the upper route closed: one more wall runs from the corridor's upper-left corner
# (-2.5, 1) up to the top wall, so from the target's side (left) only two routes lead right:
#   - central: the 2 m corridor (y in [-1, 1]) blocked by blue standing on its goal at (0, 0);
#   - lower: under the U of walls and through the 2 m gap along the bottom wall, about 1.6x
#     the central length.
# Agents 2-4 keep their spawns and goals in the (now closed-off) upper area, which opens only
# to the right-hand side of the room.
#
#   +-----------------------------------+
#   |            |  3g   4s    2g       |
#   |            |  2s   4g    3s       |   upper area: reachable from the right only
#   |            ------------           |   y = 1
#   | 0s           1(blue)          0g  |   central corridor, blocked by blue
#   |            ------------           |   y = -1
#   |            |          |           |
#   |            |          |           |   y = -5.5
#   |                                   |   lower route (long)
#   +-----------------------------------+
name: s2_2
n_agents: 5                 # [P]
room: [15.0, 15.0]
walls:                        # [x1, y1, x2, y2] (m)
  - [-2.5, 1.0, 2.5, 1.0]     # corridor, upper wall
  - [-2.5, -1.0, 2.5, -1.0]   # corridor, lower wall
  - [-2.5, -1.0, -2.5, -5.5]  # lower block, left side
  - [2.5, -1.0, 2.5, -5.5]    # lower block, right side
  - [-2.5, 1.0, -2.5, 7.5]    # closes the upper route (to the top wall)
agents:                       # spawn: [x, y, heading deg], goal: [x, y]
  - {spawn: [-6.0, 0.0, 0.0], goal: [6.0, 0.0]}          # 0 target (white)
  - {spawn: [0.0, 0.0, 180.0], goal: [0.0, 0.0]}         # 1 blue: on its goal, in the corridor
  - {spawn: [-1.5, 3.0, 26.5651], goal: [2.5, 5.0]}      # 2 purple: upper group
  - {spawn: [2.5, 3.0, 153.4349], goal: [-1.5, 5.0]}     # 3 upper group
  - {spawn: [0.5, 6.0, -90.0], goal: [0.5, 2.2]}         # 4 upper group
random_spawn:
  region: [-7.0, -7.0, 7.0, 7.0]
