# Local parallel jobs (hydra-joblib-launcher): `hydra/launcher=local`, with `-m`.
# Each job is its own process (joblib's loky backend), n_jobs of them at once.
#
# Threads: torch and NumPy each start one thread per core in every job, so n_jobs jobs would
# oversubscribe a small machine. loky gives each worker OMP_NUM_THREADS / MKL_NUM_THREADS =
# cores // n_jobs unless they are already set in the shell; set them yourself to choose, e.g.
#   OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 python -m inducenav --config-dir sweeps -m \
#       +sweep=paper_study hydra/launcher=local hydra.launcher.n_jobs=2
# Keep n_jobs x threads per job <= cores (a run's meta.json records its torch_threads).
defaults:
  - joblib
  - _self_

n_jobs: 2
backend: loky
prefer: processes
verbose: 0
