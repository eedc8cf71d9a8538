"""`key=value` command-line arguments, as Hydra overrides look, for `evaluate` and `report`."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any


class UsageError(ValueError):
    """A command line the tool cannot run: the message names the argument and what is allowed."""


def parse_bool(text: str) -> bool:
    value = text.strip().lower()
    if value in ("true", "1", "yes", "on"):
        return True
    if value in ("false", "0", "no", "off"):
        return False
    raise ValueError("expected true or false")


def positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise ValueError("expected an integer >= 1")
    return value


def nonnegative_int(text: str) -> int:
    value = int(text)
    if value < 0:
        raise ValueError("expected an integer >= 0")
    return value


def agent_list(text: str) -> tuple[int, ...]:
    """'0' or '0,2' -> (0,) or (0, 2): agent indices, each >= 0, none twice."""
    agents = tuple(int(part) for part in text.split(","))
    if any(a < 0 for a in agents) or len(set(agents)) != len(agents):
        raise ValueError("expected distinct agent indices >= 0, separated by commas")
    return agents


def directory(text: str) -> str:
    """A folder to write into: any path but an empty one (which would mean the working directory)."""
    if not text.strip():
        raise ValueError("expected a folder")
    return text


def parse_args(
    argv: Sequence[str], options: Mapping[str, tuple[Callable[[str], Any], str]]
) -> tuple[list[str], dict[str, Any]]:
    """Split `argv` into positional arguments and typed `key=value` options.

    `options` maps each allowed key to (parser, description). An unknown key or a value its
    parser rejects raises `UsageError` naming it, with the allowed keys.
    """
    positional: list[str] = []
    values: dict[str, Any] = {}
    allowed = ", ".join(f"{k}=<{desc}>" for k, (_, desc) in options.items())
    for arg in argv:
        key, eq, text = arg.partition("=")
        if not eq or "/" in key or "\\" in key:  # a path, even one with "=" in it
            positional.append(arg)
            continue
        key = key.strip().lstrip("+")
        if key not in options:
            raise UsageError(f"unknown option {key!r} (in {arg!r}); allowed: {allowed}")
        parser, desc = options[key]
        try:
            values[key] = parser(text)
        except ValueError as err:
            raise UsageError(f"bad value for {key}: {text!r} ({err}); expected {desc}") from None
    return positional, values
