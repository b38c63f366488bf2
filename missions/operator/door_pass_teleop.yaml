# yaml-language-server: $schema=../../schemas/operator.schema.json
# A scripted operator for missions/door_pass_teleop.yaml: each line holds from its time on.
# Axes in [-1, 1] (times the mission's rates); `next` switches to the next phase.
# Reach: 6 cm toward the door (door frame +y), 2.4 cm down.
- { time_s: 0.0, axes: { left_y: 1.0, right_y: -0.6 } }
- { time_s: 2.0 }
- { time_s: 2.5, buttons: [next] }
# Pull: the knob's arc about the hinge from 0 to 40°, in three straight pieces of 4 s.
- { time_s: 2.7, axes: { left_x: -0.17, left_y: -0.81 } }
- { time_s: 6.7, axes: { left_x: -0.35, left_y: -0.74 } }
- { time_s: 10.7, axes: { left_x: -0.51, left_y: -0.64 } }
- { time_s: 14.7 }
- { time_s: 15.0, buttons: [next] }
# Enter: the tail toward the gap and through the doorway (door frame), as in door_pass.yaml.
- { time_s: 15.2, axes: { left_x: -0.52, left_y: 0.53 } }
- { time_s: 23.2, axes: { left_x: -1.0, left_y: 0.63 } }
- { time_s: 29.2, axes: { left_x: -0.125, left_y: 0.775 } }
- { time_s: 37.2 }
- { time_s: 37.5, buttons: [next] }
- { time_s: 37.7 }
- { time_s: 39.5, buttons: [next] }
- { time_s: 39.7 }
# Push: the operator watches the robot go through and the door close, then says done.
- { time_s: 125.0, buttons: [done] }
