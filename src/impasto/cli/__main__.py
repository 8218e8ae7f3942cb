"""``python -m impasto.cli``: the ``impasto`` command."""

import sys

from . import main

sys.exit(main())
