"""inducenav: multi-agent robot navigation where agents learn when to ask others to make way."""

import logging
import os
import sys

__version__ = "0.1.0"


def _torchrl_logs_to_stderr() -> None:
    """torchrl writes its log lines (e.g. "Initialized LazyTensorStorage ...") to stdout unless told
    otherwise, which puts them inside the tables our CLIs and benchmarks print there. Logs belong on
    stderr; a user who set TORCHRL_CONSOLE_STREAM keeps their choice. torchrl reads the variable when
    it is imported; where it was imported before us (a benchmark importing torchrl first), its
    console handler is moved instead."""
    if "TORCHRL_CONSOLE_STREAM" in os.environ:
        return
    os.environ["TORCHRL_CONSOLE_STREAM"] = "stderr"
    if "torchrl" in sys.modules:
        for handler in logging.getLogger("torchrl").handlers:
            if isinstance(handler, logging.StreamHandler) and handler.stream is sys.stdout:
                handler.setStream(sys.stderr)


_torchrl_logs_to_stderr()
