"""Hyper-parameter schedules, as ML-Agents' `DecayedValue` (mlagents-poca.md 5)."""

from __future__ import annotations

from dataclasses import dataclass

SCHEDULES = ("linear", "constant")


@dataclass(frozen=True)
class Schedule:
    """`x(s) = (x0 - floor) * (1 - min(s, S) / S) + floor` when linear, `x0` when constant."""

    initial: float
    floor: float
    total_steps: int
    kind: str = "linear"

    def __post_init__(self) -> None:
        if self.kind not in SCHEDULES:
            raise ValueError(f"schedule {self.kind!r} is not allowed: one of {SCHEDULES}")
        if self.total_steps <= 0:
            raise ValueError(f"schedule total_steps={self.total_steps} must be > 0")

    def __call__(self, step: int) -> float:
        if self.kind == "constant":
            return self.initial
        progress = min(step, self.total_steps) / self.total_steps
        return (self.initial - self.floor) * (1.0 - progress) + self.floor
