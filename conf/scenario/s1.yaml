# S1 "baseline (open)" (paper Fig. 3a; our reconstruction, ENV_SPEC [A]).
#
# An open 15 x 15 m room with no interior walls. Five agents stand evenly on a circle of
# radius 4 m around the origin (72 deg apart, agent 0 at (-4, 0)); each faces and must reach
# its antipodal point, so every straight path runs through the centre and the agents must
# negotiate the crossing there.
#
#        4 .   . 1g            (s = spawn, g = goal; agent 0 goes left -> right)
#     0s     +     0g
#        1 .   . 4g
name: s1
n_agents: 5                 # [P]
room: [15.0, 15.0]          # width, height (m); the four outer walls are implicit
walls: []                   # open room
agents:                     # spawn: [x, y, heading deg], goal: [x, y]; goal = -spawn
  - {spawn: [-4.0000, 0.0000, 0.0], goal: [4.0000, 0.0000]}        # 0 target (white)
  - {spawn: [-1.2361, -3.8042, 72.0], goal: [1.2361, 3.8042]}      # 1 blue
  - {spawn: [3.2361, -2.3511, 144.0], goal: [-3.2361, 2.3511]}     # 2 purple
  - {spawn: [3.2361, 2.3511, -144.0], goal: [-3.2361, -2.3511]}    # 3
  - {spawn: [-1.2361, 3.8042, -72.0], goal: [1.2361, -3.8042]}     # 4
random_spawn:
  region: [-7.0, -7.0, 7.0, 7.0]
