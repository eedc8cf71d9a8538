# @package _global_
# The paper's study: every experiment x seeds, with Hydra's basic sweeper (a grid).
#   python -m inducenav --config-dir sweeps -m +sweep=paper_study
#   python -m inducenav --config-dir sweeps -m +sweep=paper_study budget=paper hydra/launcher=slurm
# 9 experiments x 3 seeds = 27 runs; each lands in <sweep dir>/<job num>_<experiment>_seed<seed>.
# Narrow or widen it from the command line by giving a key itself (it replaces the one here):
#   python -m inducenav --config-dir sweeps -m +sweep=paper_study +experiment=s3_no_inducement,s3_inducement seed=0,1
# (`hydra.sweeper.params.seed=0,1` works too; `hydra.sweeper.params.+experiment=...` does not
# parse: Hydra's override grammar has no `+` inside a key.)
hydra:
  sweep:
    dir: multirun/paper_study/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      # The key is an override, as on the command line: `+experiment` appends the group.
      +experiment: >-
        s1_ideal,s1_no_inducement,s1_inducement,s2_1_no_inducement,s2_1_inducement,
        s2_2_no_inducement,s2_2_inducement,s3_no_inducement,s3_inducement
      seed: 0,1,2
