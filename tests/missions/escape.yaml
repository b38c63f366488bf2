# Failure mission: imports outside stdlib/ and the mission folder.
name: escape
robot: ../../missions/robots/paper_snake15.yaml
phases:
  - name: start
    controller: hold
    on_enter: |
      import "../../Cargo" as c;
    on_tick: |
      import "/etc/passwd" as p;
    on_exit: |
      import "trajectories" as tr;
      log(tr::line(0.5, 1.0, [0.0], [1.0])[0].to_string());
    transitions:
      - timeout_s: 1.0
        next: done
