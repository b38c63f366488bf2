#!/usr/bin/env python3
"""The force sweep of docs/physics.md, case by case, from a sweep's output folder.

    cargo run --release -- sweep run missions/sweeps/physics_door_force.yaml \
        --keep-passed --out out/physics_force
    python3 scripts/physics-force-table.py out/physics_force [--svg docs/physics_door_force.svg] \
        [--note "2.5 ms step"] [--compare OTHER_OUT]...

Reads every case's result (`results/NNNNNN.json`) and telemetry (`runs/NNNNNN/telemetry.jsonl`,
kept for every case with `--keep-passed`) and prints, per case, what the truth says phase by
phase: the door angle the pull reaches, the hook's pull, the largest servo torque against the
stall torque, the fastest side slip, where the hook lost the knob and how hard it pulled then,
the door's push on the body, and whether the robot got through. Then, for every robot mass and
stall torque, the largest closing force at which the pull opens the door to the entry angle and
at which the robot gets through. With `--svg`, a plot of the door angle reached in the pull
against the closing force, one line per mass and torque. With `--compare`, the same cases of
another run of the sweep (e.g. at another time step: the sweep file's `physics: { step_s }`)
side by side: the door angle each reaches in the pull, the limit, and whether it got through;
`--compare` given more than once adds a pair of columns per folder.
"""

import argparse
import json
import os
import sys

from physics_ticks import SATURATED, fmt, fold_maxima, new_maxima, ticks

# Side slip (m/s) above which a grounded pair skids rather than creeps.
SKID_M_S = 0.05
# The body's centroid moving this far toward the wall (m) during the pull: the robot is dragged
# to the door instead of the door to the robot.
DRAG_M = 0.05
# The door angle the mission's enter phase needs: the kinematic simulator's pull reaches 44°,
# and the tail arm does not fit through the doorway below about 40°.
ENTRY_DEG = 40.0


def phase_of(summary, t):
    for p in summary.get("phases", []):
        if p["start_s"] <= t < p["end_s"] + 1e-9:
            return p["name"]
    return None


def case_facts(root, result):
    values = result["values"]
    summary = result.get("summary") or {}
    stall = values.get("robot_physics_servo_stall_torque_n_m", 10.6)
    facts = {
        "index": result["index"],
        "force_n": values["door_spring_closing_force_n"],
        "mass": values.get("mass_factor", 1.0),
        "torque": values.get("torque_factor", 1.0),
        "stall_n_m": stall,
        "status": result["status"],
        "outcome": summary.get("outcome"),
        "reason": summary.get("reason"),
        "duration_s": summary.get("duration_s"),
        "collisions": summary.get("collisions"),
        "phases": [p["name"] for p in summary.get("phases", [])],
    }
    tel = os.path.join(root, "runs", "%06d" % result["index"], "telemetry.jsonl")
    if not os.path.exists(tel):
        facts["telemetry"] = False
        return facts
    facts["telemetry"] = True
    per = {}
    engaged_once = False
    prev = None
    loss = None
    first_catch = None
    passed = False
    for d in ticks(tel):
        tr = d.get("truth") or {}
        fo = tr.get("forces") or {}
        ph = d["phase"]
        s = per.setdefault(
            ph,
            {
                **new_maxima(),
                "slip_max": 0.0,
                "centroid_first": None,
                "centroid_last": None,
            },
        )
        fold_maxima(s, tr, fo)
        s["slip_max"] = max(s["slip_max"], tr.get("slip_m_s", 0.0))
        body = tr.get("body")
        if body:
            c = [sum(p[i] for p in body) / len(body) for i in range(3)]
            if s["centroid_first"] is None:
                s["centroid_first"] = c
            s["centroid_last"] = c
        engaged = bool(tr.get("hook_engaged"))
        if engaged and first_catch is None:
            first_catch = d["t"]
        if engaged:
            engaged_once = True
        if prev is not None and prev[0] and not engaged and loss is None:
            loss = {"t": d["t"], "phase": ph, "pull_n": prev[1]}
        prev = (engaged, fo.get("hook_pull_n", 0.0))
        passed = bool(tr.get("passed"))
    facts["per_phase"] = per
    facts["caught_s"] = first_catch
    facts["engaged_once"] = engaged_once
    facts["loss"] = loss
    facts["through"] = passed
    return facts


def saturated(facts, phase):
    s = facts.get("per_phase", {}).get(phase)
    return s is not None and s["torque_max"] >= SATURATED * facts["stall_n_m"]


def limit(facts):
    """The first thing that goes wrong, in the order the mission meets it."""
    if not facts.get("telemetry"):
        return "no telemetry"
    if facts["through"]:
        return "through"
    if not facts["engaged_once"]:
        return "hook never catches"
    per = facts["per_phase"]
    loss = facts["loss"]
    for phase in ["centre", "pull"]:
        if loss and loss["phase"] == phase:
            return "hook lost in the %s (%.1f N)" % (phase, loss["pull_n"])
        if saturated(facts, phase):
            return "joint %d saturates in the %s" % (per[phase]["torque_joint"], phase)
    pull = per.get("pull")
    if pull is None:
        return "no pull (%s)" % (facts["reason"] or "?")
    drag = drag_m(pull)
    if drag is not None and drag <= -DRAG_M:
        return "dragged %.0f cm toward the door in the pull" % (-100 * drag)
    if pull["slip_max"] > SKID_M_S:
        return "wheels skid in the pull (%.2f m/s)" % pull["slip_max"]
    if pull["door_max_deg"] < ENTRY_DEG:
        return "pull opens %.0f° (< %.0f°)" % (pull["door_max_deg"], ENTRY_DEG)
    if loss and loss["phase"] == "enter":
        return "hook lost in the enter (%.1f N)" % loss["pull_n"]
    for phase in ["enter", "push"]:
        if saturated(facts, phase):
            return "joint %d saturates in the %s" % (per[phase]["torque_joint"], phase)
    return "not through (%d collisions)" % (facts["collisions"] or 0)


def drag_m(pull):
    """How far the body's centroid moved away from the wall plane (x) over the pull (m)."""
    if not pull or not pull["centroid_first"]:
        return None
    return pull["centroid_last"][0] - pull["centroid_first"][0]


def table(cases):
    head = (
        "| force (N) | mass | torque | caught (s) | pull: door | pull: hook | pull: torque "
        "| pull: slip | pull: drag | hook lost | enter: door min | push: door push | through "
        "| collisions | the limit |"
    )
    print(head)
    print("|" + "---|" * (head.count("|") - 1))
    for f in cases:
        per = f.get("per_phase", {})
        pull = per.get("pull")
        enter = per.get("enter")
        push = per.get("push")
        drag = drag_m(pull)
        drag = None if drag is None else 100.0 * drag
        loss = f.get("loss")
        lost = "—" if not loss else "%s %.1f s, %.1f N" % (loss["phase"], loss["t"], loss["pull_n"])
        print(
            "| %g | ×%g | ×%g | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |"
            % (
                f["force_n"],
                f["mass"],
                f["torque"],
                fmt(f.get("caught_s")),
                fmt(pull and pull["door_max_deg"], "%.1f°"),
                fmt(pull and pull["hook_max_n"], "%.1f N"),
                "—"
                if not pull
                else "%.1f N·m (j%d, %.0f %%)"
                % (pull["torque_max"], pull["torque_joint"], 100 * pull["torque_max"] / f["stall_n_m"]),
                fmt(pull and 100 * pull["slip_max"], "%.1f cm/s"),
                fmt(drag, "%+.1f cm"),
                lost,
                fmt(enter and enter["door_min_deg"], "%.1f°"),
                fmt(push and push["push_max_n"], "%.1f N"),
                "yes" if f.get("through") else "no",
                f.get("collisions"),
                limit(f),
            )
        )


def by_robot(cases):
    """The cases grouped by (mass, torque) factor: full torque first, then by mass."""
    groups = {}
    for f in cases:
        groups.setdefault((f["mass"], f["torque"]), []).append(f)
    return sorted(groups.items(), key=lambda kv: (-kv[0][1], kv[0][0]))


def pull_deg(f):
    """The largest door angle of the case's pull (°), or None if it never pulled."""
    pull = f.get("per_phase", {}).get("pull")
    return pull["door_max_deg"] if pull else None


def largest(cases):
    print()
    print("| mass | torque | largest force the pull opens to %.0f° | largest force through |" % ENTRY_DEG)
    print("|---|---|---|---|")
    for (m, t), fs in by_robot(cases):
        opens = [f["force_n"] for f in fs if (pull_deg(f) or 0.0) >= ENTRY_DEG]
        through = [f["force_n"] for f in fs if f.get("through")]
        print(
            "| ×%g | ×%g | %s | %s |"
            % (
                m,
                t,
                "%g N" % max(opens) if opens else "none of %s N" % ", ".join("%g" % f["force_n"] for f in fs),
                "%g N" % max(through) if through else "none",
            )
        )


def compare(cases, others):
    """`others`: (label, cases) of other runs of the same sweep, one pair of columns each."""
    print()
    labels = [label for label, _ in others]
    print(
        "| force (N) | mass | torque | pull: door | %s | limit | %s |"
        % (
            " | ".join("pull: door, %s" % l for l in labels),
            " | ".join("limit, %s" % l for l in labels),
        )
    )
    print("|---|---|---|---|%s---|%s" % ("---|" * len(others), "---|" * len(others)))
    by_index = [{f["index"]: f for f in o} for _, o in others]
    door = lambda c: fmt(c and pull_deg(c), "%.1f°")
    for f in cases:
        os_ = [b.get(f["index"]) for b in by_index]
        print(
            "| %g | ×%g | ×%g | %s | %s | %s | %s |"
            % (
                f["force_n"],
                f["mass"],
                f["torque"],
                door(f),
                " | ".join(door(o) for o in os_),
                limit(f),
                " | ".join(limit(o) if o else "—" for o in os_),
            )
        )


def svg(cases, path, note):
    groups = by_robot(cases)
    forces = sorted({f["force_n"] for f in cases})
    w, h, ml, mr, mt, mb = 700, 320, 60, 220, 30, 40
    fmax = max(forces)
    amax = 75.0

    def x(force):
        return ml + (w - ml - mr) * force / fmax

    def y(deg):
        return h - mb - (h - mt - mb) * min(deg, amax) / amax

    colours = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b"]
    out = [
        '<svg xmlns="http://www.w3.org/2000/svg" width="%d" height="%d" font-family="sans-serif" font-size="12">'
        % (w, h),
        '<rect width="100%" height="100%" fill="white"/>',
        '<text x="6" y="16">door_pass.yaml on the physics backend (servos 200 N·m/rad%s): largest door angle in the pull</text>' % (", " + note if note else ""),
    ]
    for deg in range(0, int(amax) + 1, 15):
        out.append(
            '<line x1="%d" y1="%.1f" x2="%d" y2="%.1f" stroke="#ddd"/><text x="%d" y="%.1f" text-anchor="end">%d°</text>'
            % (ml, y(deg), w - mr, y(deg), ml - 6, y(deg) + 4, deg)
        )
    out.append(
        '<line x1="%d" y1="%.1f" x2="%d" y2="%.1f" stroke="#888" stroke-dasharray="4 3"/><text x="%d" y="%.1f" text-anchor="end" fill="#555">entry %.0f°</text>'
        % (ml, y(ENTRY_DEG), w - mr, y(ENTRY_DEG), w - mr - 4, y(ENTRY_DEG) - 4, ENTRY_DEG)
    )
    for force in forces:
        out.append(
            '<text x="%.1f" y="%d" text-anchor="middle">%g N</text>' % (x(force), h - mb + 16, force)
        )
    out.append(
        '<text x="%.1f" y="%d" text-anchor="middle">closing force at the knob</text>'
        % ((ml + w - mr) / 2, h - 6)
    )
    for i, ((m, t), fs) in enumerate(groups):
        c = colours[i % len(colours)]
        # A case that never pulled (the hook never caught or lost the knob first) has no door
        # angle to plot.
        pts = [
            (x(f["force_n"]), y(pull_deg(f)), f.get("through"))
            for f in sorted(fs, key=lambda f: f["force_n"])
            if pull_deg(f) is not None
        ]
        if pts:
            out.append(
                '<polyline fill="none" stroke="%s" stroke-width="2" points="%s"/>'
                % (c, " ".join("%.1f,%.1f" % (px, py) for px, py, _ in pts))
            )
        for px, py, through in pts:
            fill = c if through else "white"
            out.append('<circle cx="%.1f" cy="%.1f" r="4" stroke="%s" fill="%s"/>' % (px, py, c, fill))
        ly = mt + 16 * i + 10
        label = "mass ×%g, torque ×%g%s" % (m, t, "" if pts else ": no pull")
        out.append(
            '<line x1="%d" y1="%d" x2="%d" y2="%d" stroke="%s" stroke-width="2"/><text x="%d" y="%d">%s</text>'
            % (w - mr + 10, ly, w - mr + 30, ly, c, w - mr + 34, ly + 4, label)
        )
    out.append(
        '<text x="%d" y="%d">filled: through the door</text>' % (w - mr + 10, mt + 16 * len(groups) + 14)
    )
    out.append("</svg>")
    with open(path, "w") as f:
        f.write("\n".join(out) + "\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out", help="the sweep's output folder")
    ap.add_argument("--svg", help="write the plot here")
    ap.add_argument(
        "--compare",
        action="append",
        default=[],
        help="another output folder of the same sweep (repeat for more columns)",
    )
    ap.add_argument("--note", help="added to the plot's title, e.g. the time step")
    a = ap.parse_args()
    cases = read_cases(a.out)
    table(cases)
    largest(cases)
    if a.compare:
        compare(cases, [(os.path.basename(os.path.normpath(c)), read_cases(c)) for c in a.compare])
    if a.svg:
        svg(cases, a.svg, a.note)


def read_cases(out):
    rdir = os.path.join(out, "results")
    results = []
    for name in sorted(os.listdir(rdir)):
        if name.endswith(".json"):
            with open(os.path.join(rdir, name)) as f:
                results.append(json.load(f))
    if not results:
        sys.exit("no results in %s" % rdir)
    return [case_facts(out, r) for r in results]


if __name__ == "__main__":
    main()
