# SLURM (hydra-submitit-launcher): `hydra/launcher=slurm`, with `-m`, from a login node.
# Every job is one array task; set the partition (and account, if your cluster needs one):
#   python -m inducenav --config-dir sweeps -m +sweep=paper_study budget=paper \
#       hydra/launcher=slurm hydra.launcher.partition=cpu hydra.launcher.account=myproject
# submitit's logs go to <sweep dir>/.submitit/<job id>/.
defaults:
  - submitit_slurm
  - _self_

partition: null             # e.g. cpu or gpu (your cluster's name); null: the default partition
account: null
timeout_min: 720            # budget=paper takes hours per experiment; budget=cpu about 20 minutes
cpus_per_task: 4
mem_gb: 16
gpus_per_node: null         # e.g. 1, with device=cuda
tasks_per_node: 1
nodes: 1
array_parallelism: 32       # array tasks running at once
max_num_timeout: 0          # resubmissions after a timeout (resume=<run folder> continues a run by hand)
setup:
  # one torch / BLAS thread per reserved CPU, not one per core of the node
  - export OMP_NUM_THREADS=${hydra.launcher.cpus_per_task}
  - export MKL_NUM_THREADS=${hydra.launcher.cpus_per_task}
