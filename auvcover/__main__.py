"""``python -m auvcover``: the same command line as the ``auvcover`` script."""

from .cli import entry

entry()
