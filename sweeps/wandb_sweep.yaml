# A Weights & Biases sweep over the same knobs as sweep/optuna.yaml (an alternative to it for
# users with a wandb account):
#   wandb sweep sweeps/wandb_sweep.yaml          # prints the sweep id, ENTITY/PROJECT/ID
#   wandb agent ENTITY/PROJECT/ID                # on each machine; --count N to stop after N runs
# Each run is `python -m inducenav` with the sampled values as Hydra overrides
# (${args_no_hyphens} gives `algo.learning_rate=0.00031 ...`, no leading `--`).
# logger.wandb.mode=online: the project's default is offline, which would keep the metric from
# the sweep. In a sweep wandb ignores the run's own project and id (the sweep's are used).
name: inducenav-s3-inducement
project: inducenav
program: inducenav/__main__.py  # the agent wants a program; the command below runs the module
method: bayes
metric:
  name: test/success_rate     # what inducenav.experiment logs after the test stage
  goal: maximize
parameters:
  algo.learning_rate:
    distribution: log_uniform_values
    min: 1.0e-5
    max: 1.0e-3
  algo.entropy_coeff:
    distribution: log_uniform_values
    min: 1.0e-4
    max: 5.0e-2
  algo.lmbda:
    distribution: uniform
    min: 0.9
    max: 0.99
  curiosity.strength:
    distribution: log_uniform_values
    min: 1.0e-3
    max: 0.1
command:
  - ${env}
  - ${interpreter}
  - -m
  - inducenav
  - +experiment=s3_inducement
  - logger.wandb.mode=online
  - progress=false
  - ${args_no_hyphens}
