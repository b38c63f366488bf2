#!/usr/bin/env python3
"""One door run on the physics backend, phase by phase, from its telemetry.

    serpens run missions/door_pass_physics.yaml --backend physics --out out/dp_phys -q
    python3 scripts/physics-door-run.py out/dp_phys [OTHER_OUT …] [--stall-n-m 10.6] [--ends]

Reads `OUT/telemetry.jsonl` (a `serpens run` output folder) and prints, for every phase the run
entered, what the truth says: the door angle (largest, smallest, at the end), the hook's
largest pull, the largest servo torque (its joint, its share of the stall torque) and every
joint that reached the stall torque (saturated: within 2 % of it) with the time it spent there,
the fastest and the median side slip of the grounded pairs, how many wheel pairs were on the
floor, the collision onsets by what was hit (and the range of links that hit it), how far the true head ended from its target
(phase 1 and 2), the largest distance between the estimated and the true head in the plane, how
far each of them moved in the plane over the phase's first second, the share of cycles in
which the pairs on the floor were exactly the mode's grounded pairs, and what the robot itself
could check at the phase's end: the estimated head's distance from its target and the largest
difference between a servo's goal and its reading; the true tail's distance from its target at
the end (phase 2) and when the hook lost the knob.
Then the end: the summary's outcome, `sim_passed`, collisions and largest estimate error, and
where the true body ended (the wall plane of the paper door's world is x = 0, the inside
x < 0). With `--ends`, only the end line of every folder given; with `--table`, one table row
per folder (a sweep's `runs/NNNNNN` folders are labelled with what their case changed, from the
sweep's `results/NNNNNN.json`), to read variants side by side.
"""

import argparse
import json
import math
import os
import statistics
import sys

from physics_ticks import SATURATED, fmt, fold_maxima, new_maxima, records



def plane_dist(a, b):
    return math.hypot(a[0] - b[0], a[1] - b[1])


def read_run(out, stall_n_m):
    tel = os.path.join(out, "telemetry.jsonl")
    if not os.path.exists(tel):
        sys.exit("no telemetry in %s" % out)
    phases = []
    per = {}
    summary = None
    prev_t = None
    last = None
    for d in records(tel):
        kind = d.get("type")
        if kind == "summary":
            summary = d
            continue
        if kind != "tick":
            continue
        tr = d.get("truth") or {}
        fo = tr.get("forces") or {}
        ph = d["phase"]
        if ph not in per:
            phases.append(ph)
            per[ph] = {
                "t0": d["t"],
                "t1": d["t"],
                **new_maxima(),
                "door_end": 0.0,
                "saturated_s": {},
                "slips": [],
                "grounded": [],
                "onsets": {},
                "est_err_max": 0.0,
                "head_err_end": None,
                "as_mode": 0,
                "ticks": 0,
                "first": None,
                "first_1s": None,
                "est_to_target_end": None,
                "lag_end": None,
                "tail_err_end": None,
                "lost_s": None,
            }
        s = per[ph]
        dt = 0.0 if prev_t is None else d["t"] - prev_t
        prev_t = d["t"]
        s["t1"] = d["t"]
        s["door_end"] = fold_maxima(s, tr, fo)
        for k, tau in enumerate(fo.get("joint_torque_n_m", [])):
            if abs(tau) >= SATURATED * stall_n_m:
                s["saturated_s"][k + 1] = s["saturated_s"].get(k + 1, 0.0) + dt
        grounded = tr.get("grounded") or []
        s["grounded"].append(sum(1 for g in grounded if g))
        s["ticks"] += 1
        mode = d.get("mode") or ""
        if len(mode) == len(grounded) and all((c == "G") == bool(g) for c, g in zip(mode, grounded)):
            s["as_mode"] += 1
        slips = [v for v, g in zip(fo.get("wheel_slip_m_s", []), grounded) if g]
        if slips:
            s["slips"].append(max(slips))
        for o in tr.get("collision_onsets") or []:
            w = o.get("with", "?")
            n, links = s["onsets"].get(w, (0, []))
            s["onsets"][w] = (n + 1, links + [o.get("link")])
        poses = tr.get("poses") or {}
        est = (d.get("estimate") or {}).get("head")
        true_head = poses.get("head")
        if est and true_head:
            s["est_err_max"] = max(s["est_err_max"], plane_dist(est, true_head))
            if s["first"] is None:
                s["first"] = (d["t"], true_head, est)
            elif d["t"] - s["first"][0] <= 1.0 + 1e-9:
                s["first_1s"] = (plane_dist(true_head, s["first"][1]), plane_dist(est, s["first"][2]))
        engaged = bool(tr.get("hook_engaged"))
        if last is not None and last.get("hook_engaged") and not engaged and s["lost_s"] is None:
            s["lost_s"] = d["t"]
        tail_target = (d.get("target") or {}).get("tail")
        true_tail = poses.get("tail")
        if tail_target and true_tail:
            s["tail_err_end"] = plane_dist(tail_target, true_tail)
        target = (d.get("target") or {}).get("head")
        if target and true_head:
            s["head_err_end"] = math.dist(target[:3], true_head[:3])
        if target and est:
            s["est_to_target_end"] = math.dist(target[:3], est[:3])
        goals, readings = d.get("servo_goals_rad") or [], d.get("joints_measured") or []
        if goals and len(goals) == len(readings):
            s["lag_end"] = max(abs(g - r) for g, r in zip(goals, readings))
        last = tr
    return phases, per, summary, last


def link_span(links):
    """The links that hit something, as a range: `5–25`."""
    known = [k for k in links if isinstance(k, int)]
    if not known:
        return "?"
    lo, hi = min(known), max(known)
    return "%d" % lo if lo == hi else "%d–%d" % (lo, hi)


def print_run(out, stall_n_m):
    phases, per, summary, last = read_run(out, stall_n_m)
    print("## %s" % out)
    print()
    print(
        "| phase | t (s) | door max / min / end | hook max | torque max | saturated (s) "
        "| slip max / median | grounded pairs | collision onsets | head to target at end "
        "| estimate error max | first 1 s: true / estimated head moved | contact as the mode "
        "| door push max | at the end: estimate to target, largest goal − reading "
        "| tail to target at end | hook lost at |"
    )
    print("|" + "---|" * 17)
    for ph in phases:
        s = per[ph]
        sat = ", ".join("j%d %.1f" % (k, v) for k, v in sorted(s["saturated_s"].items())) or "none"
        ons = (
            ", ".join(
                "%s %d (links %s)" % (k, n, link_span(links)) for k, (n, links) in sorted(s["onsets"].items())
            )
            or "none"
        )
        slip = (
            "%.1f / %.1f cm/s" % (100 * max(s["slips"]), 100 * statistics.median(s["slips"]))
            if s["slips"]
            else "—"
        )
        g = s["grounded"]
        print(
            "| %s | %.1f–%.1f | %.1f° / %.1f° / %.1f° | %.1f N | %.1f N·m (j%s, %.0f %%) | %s | %s "
            "| %d–%d | %s | %s | %s | %s | %.0f %% | %.1f N | %s, %s | %s | %s |"
            % (
                ph,
                s["t0"],
                s["t1"],
                s["door_max_deg"],
                s["door_min_deg"],
                s["door_end"],
                s["hook_max_n"],
                s["torque_max"],
                s["torque_joint"],
                100 * s["torque_max"] / stall_n_m,
                sat,
                slip,
                min(g),
                max(g),
                ons,
                fmt(s["head_err_end"] and 100 * s["head_err_end"], "%.1f cm"),
                fmt(100 * s["est_err_max"], "%.1f cm"),
                "—" if s["first_1s"] is None else "%.1f / %.1f cm" % tuple(100 * x for x in s["first_1s"]),
                100.0 * s["as_mode"] / max(1, s["ticks"]),
                s["push_max_n"],
                fmt(s["est_to_target_end"] and 100 * s["est_to_target_end"], "%.1f cm"),
                fmt(s["lag_end"] and 1000 * s["lag_end"], "%.0f mrad"),
                fmt(s["tail_err_end"] and 100 * s["tail_err_end"], "%.1f cm"),
                fmt(s["lost_s"], "%.1f s"),
            )
        )
    print()
    print(end_line(summary, last))


def end_facts(summary, last):
    body = (last or {}).get("body") or []
    inside = sum(1 for p in body if p[0] < 0.0)
    head = ((last or {}).get("poses") or {}).get("head")
    return {
        "outcome": summary and summary.get("outcome"),
        "reason": summary and summary.get("reason"),
        "duration_s": summary and summary.get("duration_s"),
        "sim_passed": summary and summary.get("sim_passed"),
        "collisions": summary and summary.get("collisions"),
        "max_estimate_error_m": summary and summary.get("max_estimate_error_m"),
        "door_end_deg": math.degrees((last or {}).get("door_angle_rad", 0.0)),
        "head_x_m": head and head[0],
        "inside": "%d of %d" % (inside, len(body)),
    }


def end_line(summary, last):
    e = end_facts(summary, last)
    return (
        "end: %s (%s) at %s s; sim_passed %s; %s collisions; largest estimate error %s m; "
        "door at %.1f°; true head at x = %s m; body points inside (x < 0): %s"
        % (
            e["outcome"],
            e["reason"],
            e["duration_s"],
            e["sim_passed"],
            e["collisions"],
            fmt(e["max_estimate_error_m"], "%.3f"),
            e["door_end_deg"],
            fmt(e["head_x_m"], "%.3f"),
            e["inside"],
        )
    )


def case_label(out):
    """What a sweep case's run folder changed (`runs/NNNNNN` next to `results/NNNNNN.json`):
    the values that differ from case 0's, or the folder's name outside a sweep."""
    out = os.path.normpath(out)
    name = os.path.basename(out)
    results = os.path.join(os.path.dirname(os.path.dirname(out)), "results")
    mine = os.path.join(results, name + ".json")
    first = os.path.join(results, "000000.json")
    if not (os.path.exists(mine) and os.path.exists(first)):
        return name
    with open(mine) as f:
        values = json.load(f)["values"]
    with open(first) as f:
        nominal = json.load(f)["values"]
    changed = ["%s = %s" % (k, v) for k, v in sorted(values.items()) if nominal.get(k) != v]
    return "%s: %s" % (name, "; ".join(changed) if changed else "as the mission is")


def table(outs, stall_n_m):
    head = (
        "| run | pull: door max | pull: head to target | enter: door min | enter: head to target "
        "| enter: slip max | enter: estimate error max | saturated (enter; push) | collisions "
        "| body inside at the end | sim_passed |"
    )
    print(head)
    print("|" + "---|" * 11)
    for out in outs:
        phases, per, summary, last = read_run(out, stall_n_m)
        e = end_facts(summary, last)
        pull, enter, push = per.get("pull"), per.get("enter"), per.get("push")
        sat = lambda s: ", ".join("j%d %.1f s" % kv for kv in sorted(s["saturated_s"].items())) or "none"
        print(
            "| %s | %s | %s | %s | %s | %s | %s | %s; %s | %s | %s | %s |"
            % (
                case_label(out),
                fmt(pull and pull["door_max_deg"], "%.1f°"),
                fmt(pull and pull["head_err_end"] and 100 * pull["head_err_end"], "%.1f cm"),
                fmt(enter and enter["door_min_deg"], "%.1f°"),
                fmt(enter and enter["head_err_end"] and 100 * enter["head_err_end"], "%.1f cm"),
                fmt(enter and enter["slips"] and 100 * max(enter["slips"]), "%.1f cm/s"),
                fmt(enter and 100 * enter["est_err_max"], "%.1f cm"),
                sat(enter) if enter else "—",
                sat(push) if push else "—",
                e["collisions"],
                e["inside"],
                e["sim_passed"],
            )
        )


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out", nargs="+", help="`serpens run` output folders")
    ap.add_argument("--stall-n-m", type=float, default=10.6, help="the servos' stall torque (N·m)")
    ap.add_argument("--ends", action="store_true", help="only the end line of every run")
    ap.add_argument("--table", action="store_true", help="one table row per run")
    a = ap.parse_args()
    if a.table:
        table(a.out, a.stall_n_m)
        return
    for out in a.out:
        if a.ends:
            _, _, summary, last = read_run(out, a.stall_n_m)
            print("%s: %s" % (out, end_line(summary, last)))
        else:
            print_run(out, a.stall_n_m)
            print()


if __name__ == "__main__":
    main()
