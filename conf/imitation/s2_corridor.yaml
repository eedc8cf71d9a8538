# S2's paper solution with inducement, scripted (inducenav.evaluation.scripted.S2Demonstrator,
# route "corridor"; S2-2 and S2-1): the target strafes into a lane along the corridor's lower side,
# calls when blue is 1.4-2.4 m ahead and waits behind it; blue turns and steps 0.6 m up against the
# upper wall, its narrow side across, and steps back once the target is past; the upper group
# walks to its goals giving way in turn (9.3 s on S2-2's set spawn). The counterpart without a
# call is imitation=s2_lower_route.  [A: not in the paper]
defaults:
  - "off"
  - _self_

enabled: true
demonstrator: s2_corridor
