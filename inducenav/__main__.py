"""`python -m inducenav +experiment=s3_inducement`: the paper's protocol for one experiment.

Any key can be overridden (`budget=smoke`, `curiosity=off`, `seed=3`, `env.dt=0.05`,
`scenario.path=my_room.yaml`), and `-m` runs sweeps (see `sweeps/`).
"""

from __future__ import annotations

from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from omegaconf import DictConfig

import inducenav.config  # noqa: F401  (registers the schema in Hydra's ConfigStore)

CONF_DIR = str(Path(__file__).resolve().parents[1] / "conf")


@hydra.main(config_path=CONF_DIR, config_name="config", version_base="1.3")
def main(cfg: DictConfig) -> float:
    from inducenav.experiment import check_resume_overrides, run_experiment
    from inducenav.sim.config import ConfigError
    from inducenav.sim.scenario import ScenarioError

    hydra_config = HydraConfig.get()
    try:
        if cfg.resume:
            check_resume_overrides(list(hydra_config.overrides.task))
        return run_experiment(cfg, hydra_config.runtime.output_dir)
    except (ConfigError, ScenarioError) as error:
        if hydra_config.mode == RunMode.MULTIRUN:
            raise  # Hydra records it against this job and goes on with the sweep's others
        # An error in what the user wrote (a value, a scenario file, a run folder), naming the key and what
        # is allowed: the message is what to read, without a traceback around it.
        raise SystemExit(f"{type(error).__name__}: {error}") from None


if __name__ == "__main__":
    main()
