// The door-passing mission of door_pass.yaml, built with the Rhai mission API: the same phases,
// targets and transitions (a test checks that both write identical telemetry). Comments on the
// design are in door_pass.yaml and docs/door_pass.md.
let m = mission("door_pass");
m.robot("robots/paper_snake15.yaml");
m.world("worlds/paper_door.yaml");
m.params(#{ k_p: [0.8] });
m.stdlib(["frames"]);
m.frame("door", #{ world: "door" });
m.start(#{
    frame: "door",
    base_xy_m: [0.42, -0.66],
    base_yaw: #{ deg: 90 },
    joints: [0, -0.3, 0, -0.3, 0, 0.75, 0, 0, 0, 0, 0, 0, 0, 0,
             #{ deg: 60 }, 0, #{ deg: 60 }, 0, #{ deg: 60 }, 0,
             0, 0, 0, 0, 0, 0, 0, 0, 0],
});

// Phase 1 (head pose control, s1): bring the hook to the knob, then pull along the hinge arc.
m.phase(#{
    name: "reach",
    controller: "head_pose",
    modes: "s1",
    targets: #{ head: #{
        frame: "door",
        law: "min_jerk",
        waypoints: [#{ t_s: 4.0, pose: [0.42, -0.0827, 0.2653, 0.0, -0.15, #{ deg: 90 }] }],
    } },
    transitions: [
        #{ when: `state.hook == "engaged"`, next: "pull" },
        #{ timeout_s: 6.0, next: "abort", reason: "the hook did not catch the knob" },
    ],
});
m.phase(#{
    name: "pull",
    controller: "head_pose",
    modes: "s1",
    targets: #{ head: #{
        frame: "door",
        arc: #{
            center_m: [0.0, -0.0327, 0.0],
            axis: [0.0, 0.0, 1.0],
            radius_m: 0.4219,
            from: -0.0949,
            to: #{ rad: -0.88 },
            along_axis_m: 0.2653,
            orientation: [0.0, -0.15, #{ deg: 90 }],
            turn: false,
            duration_s: 12.0,
            law: "min_jerk",
        },
    } },
    transitions: [
        #{ when: `state.hook != "engaged"`, next: "abort", reason: "lost the knob while pulling" },
        #{ timeout_s: 12.5, next: "enter" },
    ],
});

// Phase 2 (two-point control, every admissible phase-2 mode rather than Table 3's s2, see
// docs/door_pass.md): the head holds the door open, the tail goes in first.
m.phase(#{
    name: "enter",
    controller: "two_point",
    modes: "all",
    targets: #{
        head: #{ hold: true },
        tail: #{
            frame: "door",
            law: "min_jerk",
            waypoints: [
                #{ t_s: 8.0, pose: [0.55, -0.25, #{ deg: -90 }] },
                #{ t_s: 14.0, pose: [0.25, -0.06, #{ deg: -90 }] },
                #{ t_s: 22.0, pose: [0.20, 0.25, #{ deg: -90 }] },
            ],
        },
    },
    transitions: [
        #{
            when: `state.hook != "engaged" && tail_in_frame(state.frames.door, state.tail)[1] < -0.15`,
            next: "abort",
            reason: "lost the knob before the tail reached the doorway",
        },
        #{ when: `state.hook != "engaged"`, next: "release" },
        #{ timeout_s: 23.0, next: "release" },
    ],
});

// Phase 3: lower the head (the door comes to rest on the body) while the body already backs
// along its own shape, tail first, so that the lowered head part, which reaches further forward,
// stays off the leaf's outside face; then push through by shape fitting of the body's own
// shape, extended beyond the tail by an undulating curve.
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
    transitions: [#{ timeout_s: 48.0, next: "done" }],
});

m.expect(#{ outcome: "passed", max_duration_s: 120.0 });
