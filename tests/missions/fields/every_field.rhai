// The tail target of tests/missions/fields/every_field.yaml: the tail stays put.
fn tail_at(t) {
    [0.0, 0.0, 0.0]
}
