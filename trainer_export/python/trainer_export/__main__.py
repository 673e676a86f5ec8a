"""Entry point of ``python -m trainer_export``."""

import sys

from .cli import main

sys.exit(main())
