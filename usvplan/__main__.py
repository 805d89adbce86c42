"""``python -m usvplan``: the command line, as the ``usvplan`` script."""

import sys

from usvplan.cli import main

sys.exit(main())
