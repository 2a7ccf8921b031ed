"""The rules of the simulator, each written once, for the single robot and the fleet alike:
plain functions over the robots' records and the world's arrays, compiled by numba where it
is installed (:mod:`.jit`). ``docs/design.md`` says which function holds which rule."""
