# Long trips: one battery cannot reach D, a detour to the station can.
# Generated once by `python scripts/make_paper_scenarios.py` with seed 2022
# (numpy default_rng) and then frozen: these coordinates, not the script, are the
# scenarios. Maps: one line per y (y = 0 first), x along the line; . free,
# # obstacle, S start, D destination, C charging station.
# Accepted only if, with BFS shortest paths on the true map, S->D * drain > 100
# and S->C * drain <= 75 and C->D * drain <= 75.

scenarios:
  # S.#..............#..
  # #..##........##...#.
  # ..#.................
  # .........#..........
  # .........#....#...#.
  # ....................
  # .#...#.........#....
  # ...#.#..........#...
  # ............C.......
  # ....................
  # .............#..#...
  # ....#..............#
  # ....#..........#....
  # ...........#........
  # #..#.#..............
  # .....#..............
  # .#.......#..........
  # ..#.....#.....#.....
  # ........##.#..#.....
  # .................#.D
  # shortest paths: S->D 38 steps = 114 % (> 100),
  # S->C 20 = 60 %, C->D 18 = 54 % (each <= 75)
  - name: long-20x20
    grid:
      size: 20
      obstacles: [[0, 1], [0, 14], [1, 6], [1, 16], [2, 0], [2, 2], [2, 17], [3, 1], [3, 7],
                  [3, 14], [4, 1], [4, 11], [4, 12], [5, 6], [5, 7], [5, 14], [5, 15], [8, 17],
                  [8, 18], [9, 3], [9, 4], [9, 16], [9, 18], [11, 13], [11, 18], [13, 1], [13, 10],
                  [14, 1], [14, 4], [14, 17], [14, 18], [15, 6], [15, 12], [16, 7], [16, 10],
                  [17, 0], [17, 19], [18, 1], [18, 4], [19, 11]]
    robots:
      - {start: [0, 0], destination: [19, 19]}
    stations:
      - {position: [12, 8], chargers: 1}
    agent:
      battery:
        drain_per_step: 3.0
      # Not in the paper: eq 12 alone never tells a learner that running out is bad,
      # and here running out is the whole risk (docs/reproduction.md, long trips).
      reward:
        depleted: -10.0
    training:
      max_steps: 200

  # S#....#......#..
  # ...###.......#..
  # ..#....#........
  # .##.#...........
  # ..........#.....
  # ....#...........
  # .........C......
  # ................
  # .......#...#....
  # ..#.............
  # ................
  # ................
  # ................
  # .#.#.#..........
  # ...#..#.....#.#.
  # ............#..D
  # shortest paths: S->D 30 steps = 105 % (> 100),
  # S->C 15 = 52.5 %, C->D 15 = 52.5 % (each <= 75)
  - name: long-16x16
    grid:
      size: 16
      obstacles: [[1, 0], [1, 3], [1, 13], [2, 2], [2, 3], [2, 9], [3, 1], [3, 13], [3, 14],
                  [4, 1], [4, 3], [4, 5], [5, 1], [5, 13], [6, 0], [6, 14], [7, 2], [7, 8],
                  [10, 4], [11, 8], [12, 14], [12, 15], [13, 0], [13, 1], [14, 14]]
    robots:
      - {start: [0, 0], destination: [15, 15]}
    stations:
      - {position: [9, 6], chargers: 1}
    agent:
      battery:
        drain_per_step: 3.5
      # Not in the paper: eq 12 alone never tells a learner that running out is bad,
      # and here running out is the whole risk (docs/reproduction.md, long trips).
      reward:
        depleted: -10.0
    training:
      max_steps: 200
