"""torchrl's log lines go to stderr once inducenav is imported, so they stay out of printed tables."""

import os
import subprocess
import sys

import pytest

# A storage's first write logs "Initialized LazyTensorStorage ..." at INFO, as a trainer's does.
WRITE_TO_STORAGE = """
import torch
from tensordict import TensorDict
from torchrl.data import LazyTensorStorage
LazyTensorStorage(4).set(0, TensorDict({"x": torch.zeros(1)}, []))
"""


@pytest.mark.parametrize(
    "first, chosen, logs_on",
    [
        ("import inducenav\nimport torchrl\n", None, "stderr"),
        ("import torchrl\nimport inducenav\n", None, "stderr"),  # as best_policy.py imports them
        ("import inducenav\nimport torchrl\n", "stdout", "stdout"),
    ],
)
def test_torchrl_logs_on_stderr_unless_the_user_chose(first, chosen, logs_on):
    env = {k: v for k, v in os.environ.items() if k not in ("TORCHRL_CONSOLE_STREAM", "RL_LOGGING_LEVEL")}
    if chosen is not None:
        env["TORCHRL_CONSOLE_STREAM"] = chosen
    script = first + WRITE_TO_STORAGE
    out = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, check=True)
    streams = {"stdout": out.stdout, "stderr": out.stderr}
    assert "Initialized LazyTensorStorage" in streams[logs_on]
    other = "stdout" if logs_on == "stderr" else "stderr"
    assert "[torchrl]" not in streams[other]
