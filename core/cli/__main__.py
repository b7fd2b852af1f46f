"""``python -m core.cli``: the ``wombat`` command without a front end."""

import sys

from core.cli import main

sys.exit(main())
