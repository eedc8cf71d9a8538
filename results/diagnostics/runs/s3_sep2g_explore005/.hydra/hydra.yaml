hydra:
  run:
    dir: runs/s3_sep2g_explore005
  sweep:
    dir: multirun/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}_${name}_seed${seed}
  launcher:
    _target_: hydra._internal.core_plugins.basic_launcher.BasicLauncher
  sweeper:
    _target_: hydra._internal.core_plugins.basic_sweeper.BasicSweeper
    max_batch_size: null
    params: null
  help:
    app_name: ${hydra.job.name}
    header: '${hydra.help.app_name} is powered by Hydra.

      '
    footer: 'Powered by Hydra (https://hydra.cc)

      Use --hydra-help to view Hydra specific help

      '
    template: '${hydra.help.header}

      == Configuration groups ==

      Compose your configuration from those groups (group=option)


      $APP_CONFIG_GROUPS


      == Config ==

      Override anything in the config (foo.bar=value)


      $CONFIG


      ${hydra.help.footer}

      '
  hydra_help:
    template: 'Hydra (${hydra.runtime.version})

      See https://hydra.cc for more info.


      == Flags ==

      $FLAGS_HELP


      == Configuration groups ==

      Compose your configuration from those groups (For example, append hydra/job_logging=disabled
      to command line)


      $HYDRA_CONFIG_GROUPS


      Use ''--cfg hydra'' to Show the Hydra config.

      '
    hydra_help: ???
  hydra_logging:
    version: 1
    formatters:
      simple:
        format: '[%(asctime)s][HYDRA] %(message)s'
    handlers:
      console:
        class: logging.StreamHandler
        formatter: simple
        stream: ext://sys.stdout
    root:
      level: INFO
      handlers:
      - console
    loggers:
      logging_example:
        level: DEBUG
    disable_existing_loggers: false
  job_logging:
    version: 1
    formatters:
      simple:
        format: '[%(asctime)s][%(name)s][%(levelname)s] - %(message)s'
    handlers:
      console:
        class: logging.StreamHandler
        formatter: simple
        stream: ext://sys.stdout
      file:
        class: logging.FileHandler
        formatter: simple
        filename: ${hydra.runtime.output_dir}/${hydra.job.name}.log
    root:
      level: INFO
      handlers:
      - console
      - file
    disable_existing_loggers: false
  env: {}
  mode: RUN
  searchpath: []
  callbacks: {}
  output_subdir: .hydra
  overrides:
    hydra:
    - hydra.run.dir=runs/s3_sep2g_explore005
    - hydra.mode=RUN
    task:
    - +experiment=s3_inducement
    - budget=cpu
    - logger=csv
    - seed=0
    - protocol.stage1_spawn=set
    - curiosity=off
    - env.rewards.inducer_failure=0
    - env.rewards.inducee_failure=0
    - env.rewards.inducee_separation_per_metre=0.2
    - init_from=runs/s3_ideal_sep2g_continued2
    - algo.entropy_coeff=0.005
    - algo.beta_schedule=constant
    - budget.stage1_frames=1228800
    - budget.stage2_episodes=0
    - budget.test_episodes=200
    - progress=false
    - name=s3_sep2g_explore005
  job:
    name: __main__
    chdir: false
    override_dirname: +experiment=s3_inducement,algo.beta_schedule=constant,algo.entropy_coeff=0.005,budget.stage1_frames=1228800,budget.stage2_episodes=0,budget.test_episodes=200,budget=cpu,curiosity=off,env.rewards.inducee_failure=0,env.rewards.inducee_separation_per_metre=0.2,env.rewards.inducer_failure=0,init_from=runs/s3_ideal_sep2g_continued2,logger=csv,name=s3_sep2g_explore005,progress=false,protocol.stage1_spawn=set,seed=0
    id: ???
    num: ???
    config_name: config
    env_set: {}
    env_copy: []
    config:
      override_dirname:
        kv_sep: '='
        item_sep: ','
        exclude_keys: []
  runtime:
    version: 1.3.8
    version_base: '1.3'
    cwd: /work/main
    config_sources:
    - path: hydra.conf
      schema: pkg
      provider: hydra
    - path: /work/main/conf
      schema: file
      provider: main
    - path: ''
      schema: structured
      provider: schema
    output_dir: /work/main/runs/s3_sep2g_explore005
    choices:
      experiment: s3_inducement
      budget: cpu
      logger: csv
      curiosity: 'off'
      model: default
      algo: poca
      env: default
      scenario: s3
      hydra/env: default
      hydra/callbacks: null
      hydra/job_logging: default
      hydra/hydra_logging: default
      hydra/hydra_help: default
      hydra/help: default
      hydra/sweeper: basic
      hydra/launcher: basic
      hydra/output: default
  verbose: false
