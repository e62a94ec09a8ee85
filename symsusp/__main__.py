"""``python -m symsusp`` is the ``symsusp`` command."""

import sys

from .cli import main

sys.exit(main())
