# Hard inputs every classic method must handle (or refuse clearly). Angles in rad, lengths in m.
- name: zero-length segment
  space: joint
  waypoints: [[0.0, 0.2, 0.3, 0.1, 0.0], [0.5, 0.2, 0.3, 0.1, 0.0], [0.5, 0.2, 0.3, 0.1, 0.0]]
  error: "waypoints\\[2\\] repeats waypoints\\[1\\]"
- name: 1e-9 rad move
  space: joint
  waypoints: [[0.0, 0.2, 0.3, 0.1, 0.0], [1.0e-9, 0.2, 0.3, 0.1, 0.0]]
- name: one moving axis
  space: joint
  waypoints: [[0.0, 0.2, 0.3, 0.1, 0.0], [0.0, 0.2, 1.9, 0.1, 0.0]]
- name: limit-saturated move, shoulder from its lower to its upper limit
  space: joint
  waypoints: [[0.0, -1.0471975511965976, 0.0, 0.0, 0.0], [0.0, 3.141592653589793, 0.0, 0.0, 0.0]]
- name: every joint across its whole range
  space: joint
  waypoints: [[-3.141592653589793, -1.0471975511965976, -2.8797932657906435, -2.8797932657906435, -3.141592653589793],
              [3.141592653589793, 3.141592653589793, 2.356194490192345, 2.8797932657906435, 3.141592653589793]]
- name: waypoints at the workspace edge (the seed's task-space benchmark ends 0.4 mm inside)
  space: task
  waypoints: [[0.15, 0.15, 0.35], [0.05, -0.25, 0.4]]
- name: the seed's first three waypoints, back and forth
  space: task
  waypoints: [[0.15, 0.15, 0.35], [0.16, -0.05, 0.25], [0.16, 0.05, 0.25]]
- name: a waypoint out of reach (the seed's fourth)
  space: joint
  waypoints: [[0.15, 0.15, 0.35], [0.05, -0.25, 0.45]]
  error: "waypoints\\[1\\] = \\(0.05, -0.25, 0.45\\) m is out of reach"
