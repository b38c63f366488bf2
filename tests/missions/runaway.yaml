# Failure mission: an on_tick hook that never ends; the per-call budget must stop it.
name: runaway
robot: ../../missions/robots/paper_snake15.yaml
phases:
  - name: spin
    controller: hold
    on_tick: |
      let n = 0;
      loop { n += 1; }
    transitions:
      - timeout_s: 1.0
        next: done
