"""What a run ran on, cheap to import (no torch): study drivers record it without loading the stack."""

from __future__ import annotations

import os
import platform
from pathlib import Path

CPUINFO = Path("/proc/cpuinfo")

# The instruction sets a run's matmul speed depends on, and with `model.precision=auto` its
# precision: hosts that share a processor name ("AMD EPYC") differ in these.
MATMUL_FLAGS = ("avx2", "avx512f", "avx512_bf16", "amx_tile", "amx_bf16")


def _cpuinfo_field(name: str, cpuinfo: Path) -> str | None:
    try:
        for line in cpuinfo.read_text().splitlines():
            key, _, value = line.partition(":")
            if key.strip() == name:
                return value.strip()
    except OSError:
        pass
    return None


def cpu_model(cpuinfo: Path = CPUINFO) -> str:
    """The processor's name ("AMD EPYC", "Intel(R) Xeon(R) Processor"): what a run's speed, and with
    `model.precision=auto` its matmul precision, depend on."""
    return _cpuinfo_field("model name", cpuinfo) or platform.processor()


def cpu_flags(cpuinfo: Path = CPUINFO) -> list[str]:
    """Which of `MATMUL_FLAGS` the processor has, in that order; empty where /proc/cpuinfo is not."""
    flags = set((_cpuinfo_field("flags", cpuinfo) or "").split())
    return [flag for flag in MATMUL_FLAGS if flag in flags]


def host() -> dict[str, object]:
    """The machine a run or a study invocation ran on, as `meta.json` and `study.json` record it."""
    return {
        "platform": platform.platform(),
        "hostname": platform.node(),
        "cpu": cpu_model(),
        "cpu_flags": cpu_flags(),
        "cpu_count": os.cpu_count(),
        "python": platform.python_version(),
    }
