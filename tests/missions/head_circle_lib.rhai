// Mission-local functions of head_circle.
fn done_resting(state) {
    state.phase_t > 1.0
}
