# Hard inputs every classic method must handle (or refuse clearly). Angles in rad, lengths in m.
- name: zero-length segment
  space: joint
  waypoints: [[0.0, 0.2, 0.3, 0.1, 0.0], [0.5, 0.2, 0.3, 0.1, 0.0], [0.5, 0.2, 0.3, 0.1, 0.0]]
  error: "waypoints\\[2\\] repeats waypoints\\[1\\]"
- name: 1e-9 rad move
  space: joint
  waypoints: [[0.0, 0.2, 0.3, 0.1, 0.0], [1.0e-9, 0.2, 0.3, 0.1, 0.0]]
  error_for:  # at full speed it takes 1.6e-10 s: no controller runs that fast
    linear: "the motion would take 1.59e-10 s, outside the supported range \\[1e-06, 1e\\+06\\] s"
- name: one moving axis
  space: joint
  waypoints: [[0.0, 0.2, 0.3, 0.1, 0.0], [0.0, 0.2, 1.9, 0.1, 0.0]]
- name: limit-saturated move, shoulder from its lower to its upper limit (the arm ends pointing down)
  space: joint
  waypoints: [[0.0, -1.0471975511965976, 0.0, 0.0, 0.0], [0.0, 3.141592653589793, 0.0, 0.0, 0.0]]
  error: "tool goes below the ground from t = [0-9.]+ to [0-9.]+ s \\(lowest z = -0.199 m"
- name: every joint across its whole range (through the floor)
  space: joint
  waypoints: [[-3.141592653589793, -1.0471975511965976, -2.8797932657906435, -2.8797932657906435, -3.141592653589793],
              [3.141592653589793, 3.141592653589793, 2.356194490192345, 2.8797932657906435, 3.141592653589793]]
  error: "goes below the ground"
- name: limit-saturated moves that stay above the floor, base yaw, wrist pitch and roll end to end
  space: joint
  waypoints: [[-3.141592653589793, 0.0, 0.0, -2.8797932657906435, -3.141592653589793],
              [3.141592653589793, 0.0, 0.0, 2.8797932657906435, 3.141592653589793]]
- name: a 1e-12 rad segment (below what any robot resolves)
  space: joint
  waypoints: [[0.0, 0.2, 0.3, 0.1, 0.0], [1.0e-12, 0.2, 0.3, 0.1, 0.0]]
  error: "waypoints\\[1\\] is 1e-12 rad from waypoints\\[0\\], closer than 1e-09 rad"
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
