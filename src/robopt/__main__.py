"""``python -m robopt`` is the ``robopt`` command."""

import sys

from .cli import main

sys.exit(main())
