"""``python -m crashdash`` runs the CLI."""

import sys

from crashdash.cli import main

sys.exit(main())
