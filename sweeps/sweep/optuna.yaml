# @package _global_
# Optuna (TPE) search over four MA-POCA knobs, maximising the test success rate that
# `python -m inducenav` returns (inducenav.experiment.run_experiment).
#   python -m inducenav --config-dir sweeps -m +sweep=optuna +experiment=s3_inducement
#   python -m inducenav --config-dir sweeps -m +sweep=optuna budget=smoke hydra.sweeper.n_trials=2
# The best parameters and value go to <sweep dir>/optimization_results.yaml.
defaults:
  - override /hydra/sweeper: optuna   # its sampler defaults to TPE (hydra/sweeper/sampler=tpe)

hydra:
  sweep:
    dir: multirun/optuna/${name}/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    sampler:
      seed: 0               # the same trials again on a rerun
    direction: maximize
    study_name: ${name}
    storage: null           # in memory; e.g. sqlite:///optuna.db to keep or share the study
    n_trials: 30
    n_jobs: 1               # trials proposed per batch; the launcher decides how they run
    params:
      algo.learning_rate: tag(log, interval(1e-5, 1e-3))
      algo.entropy_coeff: tag(log, interval(1e-4, 5e-2))
      algo.lmbda: interval(0.9, 0.99)
      curiosity.strength: tag(log, interval(1e-3, 0.1))
