"""inducenav: multi-agent robot navigation where agents learn when to ask others to make way."""

import os

__version__ = "0.1.0"

# torchrl writes its log lines (e.g. "Initialized LazyTensorStorage ...") to stdout unless told
# otherwise, which puts them inside the tables our CLIs and benchmarks print there. Logs belong on
# stderr; a user who set TORCHRL_CONSOLE_STREAM keeps their choice. Read when torchrl is imported,
# so it holds wherever inducenav is imported first (every CLI and benchmark here).
os.environ.setdefault("TORCHRL_CONSOLE_STREAM", "stderr")
