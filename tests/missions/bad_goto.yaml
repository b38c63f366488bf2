# Failure mission: a transition to a phase that does not exist, and a phase nothing reaches.
name: bad_goto
robot: ../../missions/robots/paper_snake15.yaml
phases:
  - name: start
    controller: hold
    transitions:
      - timeout_s: 1.0
        next: opne_door
  - name: orphan
    controller: hold
