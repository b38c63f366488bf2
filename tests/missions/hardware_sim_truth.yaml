# Failure mission: meant for hardware, but a condition reads sim_truth.
name: hardware_sim_truth
hardware: true
robot: ../../missions/robots/paper_snake15.yaml
phases:
  - name: wait
    controller: hold
    transitions:
      - when: state.sim_truth.passed
        next: done
