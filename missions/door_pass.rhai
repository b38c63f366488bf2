// The door-passing mission of door_pass.yaml, built with the Rhai mission API: the same phases,
// targets and transitions (a test checks that both write identical telemetry). The door library
// (stdlib/door.rhai) computes every target from the run's door and robot; comments on the design
// are in door_pass.yaml and docs/door_pass.md.
let m = mission("door_pass");
m.robot("robots/paper_snake15.yaml");
m.world("worlds/paper_door.yaml");
m.params(#{ k_p: [0.8] });
m.stdlib(["door"]);
m.start(#{ door: #{ hook_gap_m: 0.06 } });

// A phase of head pose control (Table 3's s1, or five generated modes on a robot without it) whose
// head target and entry hook come from the library.
fn head_phase(name, enter, target, transitions) {
    #{
        name: name,
        controller: "head_pose",
        modes: #{ set: "s1", otherwise: #{ generate: 5 } },
        on_enter: "mem.door = " + enter,
        targets: #{ head: #{ rhai: target } },
        transitions: transitions,
    }
}

// Phase 1: reach for the knob, search for it if not caught, find its middle along the leaf,
// pull along its arc, recapture it once if lost.
m.phase(head_phase("reach", "door_reach_enter(mem, state)", "door_reach(t, mem.door)", [
    #{ when: `state.hook == "engaged"`, next: "centre" },
    #{ when: `state.phase_t >= door_reach_s(mem.door) + 1.0`, next: "search" },
]));
m.phase(head_phase("search", "door_search_enter(mem.door, state)", "door_search(t, mem.door)", [
    #{ when: `state.hook == "engaged"`, next: "centre" },
    #{
        when: `state.phase_t >= door_search_s(mem.door)`,
        next: "abort",
        reason: "the hook did not catch the knob (searched across it at two depths)",
    },
]));
let centre = head_phase("centre", "door_centre_enter(mem.door, state)", "door_centre(t, mem.door)", [
    #{ when: `door_centred(mem.door, state)`, next: "pull" },
    #{ when: `state.phase_t >= door_centre_s(mem.door) && state.hook == "engaged"`, next: "pull" },
    #{ when: `state.phase_t >= door_centre_s(mem.door)`, next: "recapture" },
]);
centre.on_tick = "mem.door = door_centre_tick(mem.door, state)";
m.phase(centre);
m.phase(head_phase("pull", "door_pull_enter(mem.door, state)", "door_pull(t, mem.door)", [
    #{
        when: `state.hook != "engaged" && mem.door.tries >= 1`,
        next: "abort",
        reason: "lost the knob while pulling, again after a recapture",
    },
    #{ when: `state.hook != "engaged"`, next: "recapture" },
    #{ when: `state.phase_t >= door_pull_s(mem.door) + 0.5`, next: "enter" },
]));
m.phase(head_phase("recapture", "door_recapture_enter(mem.door, state)", "door_back_off(t, mem.door)", [
    #{ when: `state.phase_t >= door_back_off_s(mem.door)`, next: "reach" },
]));

// Phase 2 (two-point control, every admissible phase-2 mode rather than Table 3's s2, see
// docs/door_pass.md): the head holds the door open, the tail goes in first.
m.phase(#{
    name: "enter",
    controller: "two_point",
    modes: "all",
    on_enter: "mem.door = door_enter_enter(mem.door, state)",
    on_tick: "mem.door = door_enter_tick(mem.door, state)",
    targets: #{ head: #{ hold: true }, tail: #{ rhai: "door_tail(t, mem.door)" } },
    transitions: [
        #{
            when: `door_shut_out(mem.door)`,
            next: "abort",
            reason: "lost the knob before the body was in the leaf's way",
        },
        #{ when: `state.phase_t >= door_tail_s(mem.door) + 1.0`, next: "release" },
    ],
});

// Phase 3: lower the head (the door comes to rest on the body) while the body already backs
// along its own shape, tail first; then push through by shape fitting of the body's own
// shape, extended beyond the tail by an undulating curve, for the body's length and the way
// to the doorway.
m.phase(#{
    name: "release",
    controller: "shape_fit",
    targets: #{ curve: #{ own_shape: #{} }, speed_m_s: -0.12 },
    transitions: [#{ timeout_s: 2.0, next: "push" }],
});
m.phase(#{
    name: "push",
    controller: "shape_fit",
    targets: #{
        curve: #{ own_shape: #{ extend: #{ serpenoid: #{ amplitude_per_m: 3.0, spatial_frequency_rad_m: 6.283 } } } },
        speed_m_s: -0.08,
    },
    transitions: [#{ when: `state.phase_t >= door_push_s(mem.door)`, next: "done" }],
});

m.expect(#{ outcome: "passed", max_duration_s: 150.0 });
