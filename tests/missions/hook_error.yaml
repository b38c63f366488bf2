# Failure mission: a Rhai runtime error in an on_enter hook (an index out of range on line 16).
# The runtime aborts and the reason carries the file, line and column of the error.
name: hook_error
robot: ../../missions/robots/paper_snake15.yaml
world: ../../missions/worlds/open_floor.yaml
phases:
  - name: settle
    controller: hold
    transitions:
      - timeout_s: 0.5
        next: broken
  - name: broken
    controller: hold
    on_enter: |
      let joints = state.joints;
      log("joint 30: " + joints[29]);
    transitions:
      - timeout_s: 1.0
        next: done
expect: { outcome: aborted, max_duration_s: 2.0 }
