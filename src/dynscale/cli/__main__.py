"""``python -m dynscale.cli``: the ``dynscale`` command."""

import sys

from . import main

sys.exit(main())
