"""What a run ran on, cheap to import (no torch): study drivers record it without loading the stack."""

from __future__ import annotations

import platform
from pathlib import Path


def cpu_model() -> str:
    """The processor's name ("AMD EPYC", "Intel(R) Xeon(R) Processor"): what a run's speed, and with
    `model.precision=auto` its matmul precision, depend on."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()
