"""``python -m photohair``: the command line (same as the ``photohair`` script)."""

import sys

from photohair.cli import main

sys.exit(main())
