# Failure mission: an on_tick hook that never ends, in a running mission. The per-call budget
# stops it and the runtime aborts the mission, naming the budget.
name: runaway_hook
robot: ../../missions/robots/paper_snake15.yaml
world: ../../missions/worlds/open_floor.yaml
phases:
  - name: settle
    controller: hold
    transitions:
      - timeout_s: 0.5
        next: spin
  - name: spin
    controller: hold
    on_tick: |
      let n = 0;
      loop { n += 1; }
    transitions:
      - timeout_s: 1.0
        next: done
expect: { outcome: aborted, max_duration_s: 5.0 }
