# S2's way through without inducement, scripted (inducenav.evaluation.scripted.S2Demonstrator,
# route "lower"): the target walks under the U of walls and through the gap along the bottom wall,
# never calls; blue stays on its goal; the upper group as in imitation=s2_corridor (15.4 s on
# S2-2's set spawn, where blue blocks the corridor and the upper area is closed). Allowed with the
# voice reminder masked, so the no-inducement experiments get cloning too.  [A: not in the paper]
defaults:
  - "off"
  - _self_

enabled: true
demonstrator: s2_lower_route
options:                    # the script's geometry (metres)
  lower_waypoints: [[-3.3, -6.5], [3.3, -6.5]]  # the target's way under the U of walls
  priority: [4, 2, 3]       # the upper group's right of way, first to last
  give_way_distance: 3.0    # an agent waits while one ranked before it is this close ahead and not on its goal
