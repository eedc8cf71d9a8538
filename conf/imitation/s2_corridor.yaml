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
