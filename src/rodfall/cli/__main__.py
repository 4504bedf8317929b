"""``python -m rodfall.cli ...``: the ``rodfall`` command without its entry point."""

from . import main

main()
