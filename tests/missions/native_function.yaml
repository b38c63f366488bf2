# A mission that calls a native Rust function, `settle_time_s()`, which the host registers
# (`NativeFunctions`; see examples/native_function.rs and tests/mission/failures.rs). Without
# the registration the call is a script error and the mission aborts, so `serpens test`, which
# registers nothing, is not the way to run it.
name: native_function
robot: ../../missions/robots/paper_snake15.yaml
world: ../../missions/worlds/open_floor.yaml
phases:
  - name: settle
    controller: hold
    on_enter: mem.settle_s = settle_time_s()
    transitions:
      - when: state.phase_t >= mem.settle_s
        next: done
