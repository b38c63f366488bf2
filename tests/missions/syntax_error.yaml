# Failure mission: a Rhai syntax error inside an inline block-scalar hook (line 9, col 18).
name: syntax_error
robot: ../../missions/robots/paper_snake15.yaml
phases:
  - name: start
    controller: hold
    on_tick: |
      let a = 1;
      let b = a +;
    transitions:
      - when: state.phase_t > (1.0
        next: done
