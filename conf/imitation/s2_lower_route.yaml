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
