"""``python -m carrot_mav``: the same command line as ``carrot-mav``."""

import sys

from carrot_mav.app.cli import main

sys.exit(main())
