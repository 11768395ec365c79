# Tool positions (m) the built-in arm reaches: the seed's first three waypoints and a fourth.
points: [[0.15, 0.15, 0.35],
         [0.16, -0.05, 0.25],
         [0.16, 0.05, 0.25],
         [0.05, -0.2, 0.35]]
