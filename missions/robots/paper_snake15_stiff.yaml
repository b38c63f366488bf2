# yaml-language-server: $schema=../../schemas/robot.schema.json
# The robot of the paper (Sec. 6, Fig. 7): 15 wheel pairs on 29 XM540-W270-R servos, with the
# servos' Position P Gain raised for the physics backend: 200 N·m/rad instead of 60, the
# stiffness at which the raised head stops sagging past the hook's capture distance
# (docs/physics.md). Everything else as missions/robots/paper_snake15.yaml.
# Format: docs/robot-file.md. Angles: a number is radians; { deg: x } is degrees.
name: paper_snake15_stiff
wheel_pairs: 15            # n
head_wheels: 2             # n_h: wheels 1..2 are lifted while the head is raised
link_length_m: 0.0985      # l
wheel_radius_m: 0.04       # r
joint_limits:
  yaw: { deg: 100 }        # 5π/9 rad
  pitch: { deg: 120 }      # 2π/3 rad
max_adjacent_lifted: 2     # n_c of condition (i)
hook_offset_m: [0.03, 0.0, -0.02]   # hook tip in the head frame
body_radius_m: 0.045       # capsule radius of each link, for collision checks
lift_height_m: 0.005       # a lifted base wheel is raised this much ("slightly", Sec. 4)
servos:
  model: XM540-W270-R
  baud: 1000000
  # ids default to joint k on id k; zero_offsets and directions default to 0 and +1.
mode_sets:
  # Table 3 of the paper.
  s1:
    phase: 1
    modes:
      - LLGGGLGGLLGGLLG
      - LLGGGLGLGLGLGLG
      - LLGGGLLGGLLGGLG
      - LLGGLGGLLGGLLGG
      - LLGGLGLGLGLGLGG
  s2:
    phase: 2
    modes:
      - LLGLLGGLGLGLGLL
      - LLGGLGLGLLGLLGL
      - LLGLLGGLGLGLLGL
      - LLGLLGLLGGLGLGL
      - LLGLLGLLGLGGLGL
# The physics backend's masses, servos and wheel friction (docs/physics.md, docs/robot-file.md):
# the defaults but for the stiffness, written out so that sweeps can vary them; the kinematic
# simulator ignores them.
physics:
  link_mass_kg: 0.2
  wheel_mass_kg: 0.01
  servo_stall_torque_n_m: 10.6
  servo_stiffness_n_m_per_rad: 200.0
  wheel_friction: 1.0
