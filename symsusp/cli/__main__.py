"""``python -m symsusp.cli`` is the ``symsusp`` command."""

import sys

from . import main

sys.exit(main())
