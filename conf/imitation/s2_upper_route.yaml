# S2-1's way through without inducement, scripted (inducenav.evaluation.scripted.S2Demonstrator,
# route "upper"): the target walks over the corridor's upper wall, between agent 4's goal and the
# goals of 2 and 3, giving way to the upper group, and never calls; blue stays on its goal; the
# upper group as in imitation=s2_corridor (12.9 s on S2-1's set spawn; S2-2 closes this route, and
# a run there is refused: the demonstrator does not converge). Allowed with the voice reminder
# masked.  [A: not in the paper]
defaults:
  - "off"
  - _self_

enabled: true
demonstrator: s2_upper_route
options:                    # the script's geometry (metres)
  upper_waypoints: [[-2.0, 3.4], [3.0, 3.4]]    # the target's way over the corridor, among the upper group
  priority: [4, 2, 3]       # the upper group's right of way, first to last (the target last of all)
  give_way_distance: 3.0    # an agent waits while one ranked before it is this close ahead and not on its goal
