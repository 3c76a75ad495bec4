"""``python -m spacectl.cli``: the command line, as the ``spacectl`` console script runs it."""

from . import main

main()
