"""``python -m benchmarks``: the fleet-step benchmark (``--quick`` for a smoke run).

``python -m benchmarks sweep``: sweep runs per second on 1 and 2 local workers
(:mod:`benchmarks.sweep_scaling`; ``--quick`` there too).
"""

import sys

if __name__ == "__main__":  # worker processes may import this module: run nothing then
    if sys.argv[1:2] == ["sweep"]:
        from benchmarks.sweep_scaling import main

        sys.exit(main(sys.argv[2:]))
    from benchmarks.fleet_step import main

    sys.exit(main())
