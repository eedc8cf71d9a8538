# The study as it reproduces best on two CPU cores (results/README.md, "Where the paper's findings
# stand"): the same 17 runs at budget=cpu_finetune, each walled situation cloned from a scripted
# solution of its own variant (with the call: the target calls and the blocker steps aside; without
# it: the detour), S1 and S3 without inducement as they are (S1 needs no help, and no script
# converges S3 without the call), and S1 with the call from the quiet start. With no script to
# clone, S1's uniform start (voice_prior 0.5) spends every reminder of every episode and its policy
# keeps them to the test (the target 2.99 of 3, 97-100% of them failing the inducer's rule). In their
# second logged batch of stage 1 the cloned policies call 3-7 times an episode (all agents), the
# quiet start (voice_prior 0.02) 9-10, the uniform one 15 (results/README.md, session 18). The paper
# cloned nothing; see the README's "Differences from the paper".
#   python benchmarks/paper_study.py --plan benchmarks/plans/cloned.yaml \
#       --out results/paper-study-cloned --work runs/paper-study-cloned
budget: cpu_finetune
experiments:
  s3_no_inducement: {seeds: 3}
  s3_inducement:
    seeds: 3
    overrides: [imitation=s3_scripted]
  s2_2_no_inducement:
    seeds: 3
    overrides: [imitation=s2_lower_route]
  s2_2_inducement:
    seeds: 3
    overrides: [imitation=s2_corridor, imitation.options.lane_from_x=-2.2]
  s2_1_no_inducement:
    seeds: 1
    overrides: [imitation=s2_upper_route]
  s2_1_inducement:
    seeds: 1
    overrides: [imitation=s2_corridor, imitation.options.lane_from_x=-2.2]
  s1_no_inducement: {seeds: 1}
  s1_inducement:
    seeds: 1
    overrides: [model.actor.voice_prior=0.02]
  s1_ideal: {seeds: 1}
