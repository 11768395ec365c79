# Joint angles (rad): base_yaw, shoulder, elbow, wrist_pitch, wrist_roll.
# The first two are the seed's joint-space benchmark, [44.99, -0.9, 38.32, -41.09, 0.44] deg
# and [-78.69, -24.54, 22.83, -10.93, 0.34] deg.
joints: [[0.7852236, -0.0157080, 0.6688004, -0.7171509, 0.0076794],
         [-1.3733864, -0.4283039, 0.3984538, -0.1907645, 0.0059341],
         [0.0, 0.2, 0.6, -0.5, 0.2]]
