# The root config: `python -m inducenav +experiment=s3_inducement` (see conf/experiment/).
# Every key is typed by inducenav.config.InduceNavConfig; groups hold the numbers.
defaults:
  - inducenav_schema
  - scenario: s3
  - env: default
  - algo: poca
  - model: default
  - curiosity: "on"
  - imitation: "off"
  - logger: [csv, wandb]
  - budget: cpu
  - _self_

name: default               # the experiment's name (set by conf/experiment/*)
seed: 0                     # drives NumPy, torch and the environment
device: cpu                 # cpu | cuda | cuda:N (the simulator stays in NumPy)
progress: true              # the progress bar
resume: null                # a run folder to continue: resume=runs/s3_inducement/2026-...
init_from: null             # start from another run's trained weights: a run folder (its last stage) or a checkpoint directory

protocol:
  stage1: true              # false: no stage 1; stage 2 starts from init_from (e.g. another run's stage1/checkpoints)
  stage1_spawn: random      # stage 1 trains on random spawns ([P]); the ideal experiment: set
  stage2: true              # stage 2: continue on the set spawn for budget.stage2_episodes
  test: true                # test: evaluate budget.test_episodes on the set spawn
  deterministic_test: false # the paper's inference samples actions
  test_policy: last         # last: the policy at the end of training (the paper) | best: the one stage 2 kept at its best-scoring round (stage2/best/)

hydra:
  run:
    dir: ${inducenav_run_dir:${resume},${name},${now:%Y-%m-%d_%H-%M-%S}}   # runs/<name>/<time>; resume=<run>: <run>/resumes/<time>
  sweep:
    dir: multirun/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}_${name}_seed${seed}
  job:
    chdir: false
