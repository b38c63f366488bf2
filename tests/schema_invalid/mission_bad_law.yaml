# yaml-language-server: $schema=../../schemas/mission.schema.json
# Malformed: `cubic` is not a time law.
name: bad
robot: ../../missions/robots/paper_snake15.yaml
phases:
  - name: a
    controller: joint_pose
    targets:
      joints: { to: [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0], duration_s: 1.0, law: cubic }
