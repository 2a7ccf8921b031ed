# An ASCII map: one line per y (y = 0 first), x along the line; '.' free, '#' obstacle.
name: ascii-corridors
grid:
  size: 6
  ascii: |
    ......
    .##.#.
    ......
    .#.##.
    .#....
    ......
robots:
  - {start: [0, 0], destination: [5, 5]}
  - {start: [5, 0], destination: [0, 5]}
stations:
  - {position: [2, 2], chargers: 1}
