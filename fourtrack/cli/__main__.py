"""``python -m fourtrack.cli``: the same as the ``fourtrack`` command."""

import sys

from fourtrack.cli.app import main

sys.exit(main())
