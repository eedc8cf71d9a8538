name: s1_no_inducement
seed: 9
device: cpu
progress: false
resume: null
init_from: null
protocol:
  stage1_spawn: random
  stage2: true
  test: true
  deterministic_test: false
  stage1: true
  test_policy: last
scenario:
  name: s1
  situation: null
  n_agents: 5
  room:
  - 15.0
  - 15.0
  agents:
  - spawn:
    - -4.0
    - 0.0
    - 0.0
    goal:
    - 4.0
    - 0.0
  - spawn:
    - -1.2361
    - -3.8042
    - 72.0
    goal:
    - 1.2361
    - 3.8042
  - spawn:
    - 3.2361
    - -2.3511
    - 144.0
    goal:
    - -3.2361
    - 2.3511
  - spawn:
    - 3.2361
    - 2.3511
    - -144.0
    goal:
    - -3.2361
    - -2.3511
  - spawn:
    - -1.2361
    - 3.8042
    - -72.0
    goal:
    - 1.2361
    - -3.8042
  walls: []
  random_spawn:
    region:
    - -7.0
    - -7.0
    - 7.0
    - 7.0
  path: null
env:
  dt: 0.1
  substeps: 2
  episode_length: 30.0
  spawn: set
  collision: remove
  min_goal_distance: 2.0
  goal_radius: 0.5
  agent:
    width: 0.85
    depth: 0.65
    forward_speed: 1.4
    backward_speed: 0.7
    side_speed: 0.7
    rotation_speed_deg: 120.0
  sensor:
    n_rays: 15
    fov_deg: 200.0
    ray_length: 5.0
  inducement:
    enabled: false
    radius: 2.5
    duration: 2.0
    cooldown: 8.0
    max_uses: 3
    inducer_min_progress: 1.0
    inducee_min_separation_gain: 0.5
    inducee_min_displacement: 1.0
    mask_unavailable: false
  rewards:
    on_goal_per_second: 0.03333333333333333
    collision: -1.0
    inducer_success: 0.12
    inducer_failure: -0.12
    inducee_success: 0.12
    inducee_failure: -0.12
    group_penalty_per_second: -0.03333333333333333
    goal_progress_per_metre: 0.1
    progress_distance: geodesic
    geodesic_clearance: 0.5
    inducee_separation_per_metre: 0.0
  goal_angle_encoding: scaled
algo:
  gamma: 0.99
  lmbda: 0.95
  learning_rate: 0.0003
  learning_rate_schedule: linear
  clip_epsilon: 0.2
  epsilon_schedule: linear
  entropy_coeff: 0.005
  beta_schedule: linear
  num_epochs: 3
  frames_per_batch: 2048
  minibatch_size: 256
  value_coeff: 0.5
  baseline_coeff: 0.25
  max_grad_norm: 0.0
  critic_warmup_frames: 0
  advantage_normalization: mean_std
  target_kl: 0.0
  stagger_episodes: false
  time_horizon: 0
model:
  normalize: true
  precision: float32
  actor:
    hidden_units: 256
    num_layers: 3
    conditioning: hyper
    hyper_units: 32
    hyper_rank: 4
    voice_prior: 0.5
  critic:
    hidden_units: 256
    num_layers: 3
    num_heads: 4
    count_feature: true
curiosity:
  enabled: true
  strength: 0.02
  gamma: 0.99
  hidden_units: 128
  num_layers: 2
  model_units: 256
  forward_weight: 0.2
  loss_multiplier: 10.0
  learning_rate_schedule: follow
  conditioning: none
imitation:
  enabled: false
  demonstrator: s3_scripted
  episodes: 16
  noise: 0.0
  strength: 0.5
  steps: 0
  batch_size: 256
  min_success: 0.9
  options: {}
logger:
  wandb: null
  csv:
    enabled: true
  tensorboard: null
budget:
  num_envs: 64
  stage1_frames: 1646592
  stage2_episodes: 704
  test_episodes: 1000
  checkpoint_interval: 10
  validation_episodes: 100
  validation_interval: 10
  validation_criterion: safe_success
