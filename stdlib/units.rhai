// Units. Every function returns SI units: m, rad, s, m/s, rad/s.
// `deg` is also built into the engine, so it works without this module.

/// Degrees to radians.
fn deg(x) { x * PI() / 180.0 }

/// Radians to degrees.
fn to_deg(x) { x * 180.0 / PI() }

/// Degrees per second to radians per second.
fn deg_s(x) { x * PI() / 180.0 }

/// Centimetres to metres.
fn cm(x) { x / 100.0 }

/// Millimetres to metres.
fn mm(x) { x / 1000.0 }
