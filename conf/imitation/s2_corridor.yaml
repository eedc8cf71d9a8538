# S2's paper solution with inducement, scripted (inducenav.evaluation.scripted.S2Demonstrator,
# route "corridor"; S2-2 and S2-1): the target strafes into a lane along the corridor's lower side,
# calls when blue is 1.4-2.4 m ahead and waits behind it; blue turns and steps about 0.4 m up against the
# upper wall, its narrow side across, and steps back once the target is past; the upper group
# walks to its goals giving way in turn (9.4 s on the set spawns of S2-2 and S2-1). The counterparts
# without a call are imitation=s2_lower_route (S2-2) and imitation=s2_upper_route (S2-1).  [A: not in the paper]
defaults:
  - "off"
  - _self_

enabled: true
demonstrator: s2_corridor
options:                    # the script's geometry (metres)
  lane_y: -0.47             # the target's lane along the corridor's lower side (it rests within 4 cm of it)
  lane_from_x: null         # where it steps into the lane: null = at once, at its spawn (x = -6, nothing near
                            # to see its lane by); -2.2 = in the corridor's mouth, its side rays on the walls
  aside: [0.0, 0.5]         # where blue steps to when called (it stops within 0.1 m, at y = 0.41)
  priority: [4, 2, 3]       # the upper group's right of way, first to last
  give_way_distance: 3.0    # an agent waits while one ranked before it is this close ahead and not on its goal
