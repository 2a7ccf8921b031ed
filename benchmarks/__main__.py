"""``python -m benchmarks``: the fleet-step benchmark (``--quick`` for a smoke run)."""

import sys

from benchmarks.fleet_step import main

sys.exit(main())
