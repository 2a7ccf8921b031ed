"""``python -m benchmarks``: every speed figure, its target and its ratio to the bare-API floor
(:mod:`benchmarks.suite`; ``--quick`` for a smoke run, ``--json PATH`` to keep them).

``python -m benchmarks fleet-step``: robot-steps per second of the fleet env alone
(:mod:`benchmarks.fleet_step`). ``python -m benchmarks sweep``: sweep runs per second on 1 and
2 local workers (:mod:`benchmarks.sweep_scaling`). ``python -m benchmarks compare --baseline
PATH``: this checkout's fleet step beside another checkout's, side by side
(:mod:`benchmarks.compare`). ``python -m benchmarks dispatch``: a lifelong fleet with a
task stream and a dispatcher beside the same fleet with its own tasks
(:mod:`benchmarks.dispatch_speed`).
"""

import sys

if __name__ == "__main__":  # worker processes may import this module: run nothing then
    command = sys.argv[1:2]
    if command == ["sweep"]:
        from benchmarks.sweep_scaling import main

        sys.exit(main(sys.argv[2:]))
    if command == ["compare"]:
        from benchmarks.compare import main

        sys.exit(main(sys.argv[2:]))
    if command == ["dispatch"]:
        from benchmarks.dispatch_speed import main

        sys.exit(main(sys.argv[2:]))
    if command == ["fleet-step"]:
        from benchmarks.fleet_step import main

        sys.exit(main(sys.argv[2:]))
    from benchmarks.suite import main

    sys.exit(main(sys.argv[1:]))
