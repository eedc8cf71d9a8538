# The world's numbers (ENV_SPEC). [P]: stated in the paper; [A]: our assumption, listed in
# the README's "Differences from the paper". Times in seconds, lengths in metres.
dt: 0.1                     # [A] decision step (the paper decided every 60 Hz frame)
substeps: 2                 # [A] physics sub-steps per decision
episode_length: 30.0        # [P]
spawn: set                  # set | random  [P: both variants exist]
collision: remove           # remove | penalize  [P: crashed agents leave the world]
min_goal_distance: 2.0      # [P] random spawns: goal at least this far from the agent's spawn
goal_radius: 0.5            # [A] an agent is on goal when its centre is inside this disc
goal_angle_encoding: scaled # [P] scaled: angle to the goal / pi | cos_sin: its cosine and sine (not the paper's: no jump behind the agent)
agent:
  width: 0.85               # [P] box side to side
  depth: 0.65               # [P] box front to back
  forward_speed: 1.4        # [P]
  backward_speed: 0.7       # [P]
  side_speed: 0.7           # [P]
  rotation_speed_deg: 120.0 # [A]
sensor:
  n_rays: 15                # [P]
  fov_deg: 200.0            # [P]
  ray_length: 5.0           # [P]
inducement:
  enabled: true
  radius: 2.5               # [P] recipients within this distance of the inducer
  duration: 2.0             # [P]
  cooldown: 8.0             # [P]
  max_uses: 3               # [P] per agent and episode
  inducer_min_progress: 1.0        # [P] inducer must come this much closer to its goal
  inducee_min_separation_gain: 0.5 # [P] recipient-inducer distance must grow by this
  inducee_min_displacement: 1.0    # [P] recipient must move at least this far
  mask_unavailable: false          # [A] mask the voice choice while a press would do nothing (cooldown, used up, inducee)
rewards:
  on_goal_per_second: 0.03333333333333333        # [P] 1/30 per second on goal
  collision: -1.0                                 # [A] once, at the crash
  inducer_success: 0.12                           # [A]
  inducer_failure: -0.12                          # [A]
  inducee_success: 0.12                           # [P]
  inducee_failure: -0.12                          # [A]
  group_penalty_per_second: -0.03333333333333333  # [P for the -1.0 maximum over 30 s]
  goal_progress_per_metre: 0.0                    # [A] potential-based shaping, k per metre closer to the goal (paper: none)
  progress_distance: euclidean                    # [A] euclidean | geodesic (shortest way around the walls) for that reward
  geodesic_clearance: 0.5                         # [A] geodesic: its waypoints stand this far out from wall ends
  inducee_separation_per_metre: 0.0               # [A] shaping, k per metre an inducee moves away from an inducer with the farther goal during its event (paper: none)
