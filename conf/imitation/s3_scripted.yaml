# S3's paper solution, scripted (inducenav.evaluation.scripted.s3_demonstrator): the target walks
# at the door, calls 1.3 m before it without stopping (and keeps pressing, which does nothing
# more, for the next metre); blue and purple back away while called and return once it is past
# (6.8 s on the set spawn). The imitation weight stays constant (ML-Agents' default, steps: 0):
# falling to 0 over stage 1 it left a policy that imitated the demonstrations at their states
# and still got 0% on the set spawn (results/diagnostics/README.md).  [A: not in the paper]
defaults:
  - "off"
  - _self_

enabled: true
options:                    # the script's geometry (metres)
  call_distance: 6.3        # the target calls this far from its goal: 1.3 m before the door
  call_zone: 1.0            # and keeps pressing for this far on, so that the call is a stretch of states
