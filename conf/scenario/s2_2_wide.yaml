# S2-2 with a 2.14 m corridor instead of 2 m: a sensitivity variant of our reconstruction (ENV_SPEC
# says "about 2 m wide" [A]). 2.14 m is about the widest the corridor can be while blue standing on
# its goal still closes it: beside blue (0.85 m wide across the corridor) each side leaves
# (2.14 - 0.85) / 2 = 0.645 m, less than an agent's 0.65 m depth, so no agent fits past, not even
# sideways. Once blue steps aside, the target in its lane has about 0.4 m to spare instead of 0.2 m
# (S3's door: 0.35 m). Everything else as s2_2. With imitation=s2_corridor, blue's aside point moves
# with the upper wall: imitation.options.aside=[0.0,0.55]. results/README.md, paper-study-imitation-s2-wide/.
name: s2_2_wide
situation: s2_2               # compared with the paper's S2-2 and checked against its S2-2 finding
n_agents: 5                 # [P]
room: [15.0, 15.0]
walls:                        # [x1, y1, x2, y2] (m)
  - [-2.5, 1.07, 2.5, 1.07]   # corridor, upper wall
  - [-2.5, -1.07, 2.5, -1.07] # corridor, lower wall
  - [-2.5, -1.07, -2.5, -5.5] # lower block, left side
  - [2.5, -1.07, 2.5, -5.5]   # lower block, right side
  - [-2.5, 1.07, -2.5, 7.5]   # closes the upper route (to the top wall)
agents:                       # spawn: [x, y, heading deg], goal: [x, y]
  - {spawn: [-6.0, 0.0, 0.0], goal: [6.0, 0.0]}          # 0 target (white)
  - {spawn: [0.0, 0.0, 180.0], goal: [0.0, 0.0]}         # 1 blue: on its goal, in the corridor
  - {spawn: [-1.5, 3.0, 26.5651], goal: [2.5, 5.0]}      # 2 purple: upper group
  - {spawn: [2.5, 3.0, 153.4349], goal: [-1.5, 5.0]}     # 3 upper group
  - {spawn: [0.5, 6.0, -90.0], goal: [0.5, 2.2]}         # 4 upper group
random_spawn:
  region: [-7.0, -7.0, 7.0, 7.0]
