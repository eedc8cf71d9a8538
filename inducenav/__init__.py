"""inducenav: multi-agent robot navigation where agents learn when to ask others to make way."""

__version__ = "0.1.0"
