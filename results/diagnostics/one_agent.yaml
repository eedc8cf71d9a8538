# Diagnostic: one agent in the open S1 room (spawn and goal of S1's agent 0; random spawns as S1).
name: one_agent
n_agents: 1
room: [15.0, 15.0]
walls: []
agents:
  - {spawn: [-4.0, 0.0, 0.0], goal: [4.0, 0.0]}
random_spawn:
  region: [-7.0, -7.0, 7.0, 7.0]
