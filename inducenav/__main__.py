"""`python -m inducenav +experiment=s3_inducement`: the paper's protocol for one experiment.

Any key can be overridden (`budget=smoke`, `curiosity=off`, `seed=3`, `env.dt=0.05`,
`scenario.path=my_room.yaml`), and `-m` runs sweeps (see `sweeps/`).
"""

from __future__ import annotations

from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

import inducenav.config  # noqa: F401  (registers the schema in Hydra's ConfigStore)

CONF_DIR = str(Path(__file__).resolve().parents[1] / "conf")


@hydra.main(config_path=CONF_DIR, config_name="config", version_base="1.3")
def main(cfg: DictConfig) -> float:
    from inducenav.experiment import check_resume_overrides, run_experiment

    hydra_config = HydraConfig.get()
    if cfg.resume:
        check_resume_overrides(list(hydra_config.overrides.task))
    return run_experiment(cfg, hydra_config.runtime.output_dir)


if __name__ == "__main__":
    main()
