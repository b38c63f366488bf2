"""What `physics-door-run.py` and `physics-force-table.py` read alike from a run's telemetry:
its lines, and per phase the truth's largest door angle, hook pull, door push and servo torque.
"""

import json
import math

# A joint counts as saturated at this fraction of its stall torque (the servo law bounds the
# torque at the stall torque; the truth's torque is that law's own, so it reaches it exactly).
SATURATED = 0.98


def records(path):
    """Every line of a telemetry file, parsed."""
    with open(path) as f:
        for line in f:
            line = line.strip()
            if line:
                yield json.loads(line)


def ticks(path):
    """The tick records of a telemetry file."""
    return (d for d in records(path) if d.get("type") == "tick")


def fmt(x, spec="%.1f"):
    return "—" if x is None else spec % x


def new_maxima():
    """The per-phase extremes `fold_maxima` keeps, before the phase's first tick."""
    return {
        "door_max_deg": 0.0,
        "door_min_deg": 1e9,
        "hook_max_n": 0.0,
        "push_max_n": 0.0,
        "torque_max": 0.0,
        "torque_joint": None,
    }


def fold_maxima(s, truth, forces):
    """Folds one tick's truth (`truth`, its `forces`) into the extremes `s`; returns the tick's
    door angle (degrees)."""
    # The closed stop is soft: a closed door reads a hair below 0.
    deg = max(0.0, math.degrees(truth.get("door_angle_rad", 0.0)))
    s["door_max_deg"] = max(s["door_max_deg"], deg)
    s["door_min_deg"] = min(s["door_min_deg"], deg)
    s["hook_max_n"] = max(s["hook_max_n"], forces.get("hook_pull_n", 0.0))
    s["push_max_n"] = max(s["push_max_n"], forces.get("door_push_n", 0.0))
    for k, tau in enumerate(forces.get("joint_torque_n_m", [])):
        if abs(tau) > s["torque_max"]:
            s["torque_max"] = abs(tau)
            s["torque_joint"] = k + 1
    return deg
