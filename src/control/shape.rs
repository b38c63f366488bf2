//! Shape fitting to a backbone curve (Sec. 4.1, Eq. 9–11).
//!
//! A [`Curve`] is given by its curvatures `κ_y(s)` (about the yaw axis) and `κ_p(s)` (about the
//! pitch axis). Joint `i` sits at `s_i = s_h − i·l` and takes
//! `ψ_i = −∫_{s_i−l}^{s_i+l} κ(s, i) ds` with `κ = κ_y` for odd (yaw) and `κ_p` for even (pitch)
//! joints (Eq. 10, 11). Moving `s_h` along the curve generates the motion; with passive wheels only
//! an undulating curve propels the robot.
//!
//! Curvature profiles ([`Profile`]):
//! - `Serpenoid { amplitude_rad: α, spatial_frequency_rad_m: ω, phase_rad: β, bias_per_m: κ₀ }`:
//!   `κ(s) = −α ω sin(ω s + β) + κ₀` — Hirose's serpenoid; `α` is the amplitude of the tangent
//!   angle (rad), `ω` the spatial frequency (rad/m), `β` the phase (rad), `κ₀` a constant curvature
//!   that bends the mean path into an arc (1/m).
//! - `Segments`: piecewise-constant curvature, each segment a length (m) and a curvature (1/m),
//!   starting at `s = start_m`; outside the segments the curvature is 0.
//! - `Table`: curvature sampled on cells of equal length (used for the body's own shape).
//! - `Zero`: a straight line.
//!
//! [`Curve::own_shape`] builds the curve of the body's present posture (`κ ≈ −ψ_i / 2l` on the
//! `2l` cell around each joint, which reproduces `ψ_i` exactly under Eq. 10), extended beyond the
//! tail by a chosen curve, so that decreasing `s_h` makes the body follow its own path tail first
//! ("the body shape is propagated backwards", Sec. 3).

/// A curvature profile `κ(s)` (1/m).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Profile {
    Zero,
    Serpenoid {
        amplitude_rad: f64,
        spatial_frequency_rad_m: f64,
        phase_rad: f64,
        #[serde(default)]
        bias_per_m: f64,
    },
    Segments {
        start_m: f64,
        segments: Vec<(f64, f64)>,
    },
    Table {
        start_m: f64,
        cell_m: f64,
        values_per_m: Vec<f64>,
    },
}

impl Profile {
    /// `κ(s)`.
    pub fn curvature(&self, s_m: f64) -> f64 {
        match self {
            Profile::Zero => 0.0,
            Profile::Serpenoid {
                amplitude_rad,
                spatial_frequency_rad_m,
                phase_rad,
                bias_per_m,
            } => {
                -amplitude_rad
                    * spatial_frequency_rad_m
                    * (spatial_frequency_rad_m * s_m + phase_rad).sin()
                    + bias_per_m
            }
            Profile::Segments { start_m, segments } => {
                let mut a = *start_m;
                for &(len, k) in segments {
                    if s_m >= a && s_m < a + len {
                        return k;
                    }
                    a += len;
                }
                0.0
            }
            Profile::Table {
                start_m,
                cell_m,
                values_per_m,
            } => {
                let x = (s_m - start_m) / cell_m;
                if x < 0.0 || x >= values_per_m.len() as f64 {
                    0.0
                } else {
                    values_per_m[x as usize]
                }
            }
        }
    }

    /// `∫_a^b κ(s) ds`, exact for every profile (closed form or piecewise sums).
    pub fn integral(&self, a: f64, b: f64) -> f64 {
        match self {
            Profile::Zero => 0.0,
            Profile::Serpenoid {
                amplitude_rad,
                spatial_frequency_rad_m: w,
                phase_rad,
                bias_per_m,
            } => {
                // ∫ −αω sin(ωs+β) ds = α cos(ωs+β).
                amplitude_rad * ((w * b + phase_rad).cos() - (w * a + phase_rad).cos())
                    + bias_per_m * (b - a)
            }
            Profile::Segments { start_m, segments } => {
                let mut s0 = *start_m;
                let mut total = 0.0;
                for &(len, k) in segments {
                    total += k * overlap(a, b, s0, s0 + len);
                    s0 += len;
                }
                total
            }
            Profile::Table {
                start_m,
                cell_m,
                values_per_m,
            } => values_per_m
                .iter()
                .enumerate()
                .map(|(c, k)| {
                    let lo = start_m + c as f64 * cell_m;
                    k * overlap(a, b, lo, lo + cell_m)
                })
                .sum(),
        }
    }
}

/// Signed length of `[a, b] ∩ [lo, hi]` (negative when `b < a`).
fn overlap(a: f64, b: f64, lo: f64, hi: f64) -> f64 {
    let (x, y, sign) = if a <= b { (a, b, 1.0) } else { (b, a, -1.0) };
    sign * (y.min(hi) - x.max(lo)).max(0.0)
}

/// A backbone curve: yaw and pitch curvature, plus an optional curve used beyond `split_m`
/// (below it, toward the tail).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Curve {
    pub yaw: Profile,
    pub pitch: Profile,
    /// For `s < split_m` the curvatures come from `beyond` (the extension past the tail).
    #[serde(default)]
    pub beyond: Option<(f64, Box<Curve>)>,
}

impl Curve {
    /// A curve with yaw curvature only.
    pub fn planar(yaw: Profile) -> Self {
        Curve {
            yaw,
            pitch: Profile::Zero,
            beyond: None,
        }
    }

    /// `∫_a^b κ(s, i) ds` for a joint of the given parity (Eq. 11), honouring the extension.
    pub fn integral(&self, a: f64, b: f64, yaw: bool) -> f64 {
        let own = |c: &Curve, x: f64, y: f64| {
            if yaw {
                c.yaw.integral(x, y)
            } else {
                c.pitch.integral(x, y)
            }
        };
        match &self.beyond {
            None => own(self, a, b),
            Some((split, rest)) => {
                let (lo, hi) = (a.min(b), a.max(b));
                let sign = if a <= b { 1.0 } else { -1.0 };
                let below = if lo < *split {
                    rest.integral(lo, hi.min(*split), yaw)
                } else {
                    0.0
                };
                let above = if hi > *split {
                    own(self, lo.max(*split), hi)
                } else {
                    0.0
                };
                sign * (below + above)
            }
        }
    }

    /// `κ_y(s)`, `κ_p(s)`.
    pub fn curvature(&self, s_m: f64) -> (f64, f64) {
        match &self.beyond {
            Some((split, rest)) if s_m < *split => rest.curvature(s_m),
            _ => (self.yaw.curvature(s_m), self.pitch.curvature(s_m)),
        }
    }

    /// Joint angles of Eq. (10) for the head at `s_h`: `ψ_i = −∫_{s_i−l}^{s_i+l} κ(s, i) ds`,
    /// `s_i = s_h − i·l`, for `i = 1..=joints`.
    pub fn joint_angles(&self, s_h_m: f64, link_length_m: f64, joints: usize, out: &mut [f64]) {
        for (i0, psi) in out.iter_mut().enumerate().take(joints) {
            let i = i0 + 1;
            let s_i = s_h_m - i as f64 * link_length_m;
            *psi = -self.integral(s_i - link_length_m, s_i + link_length_m, i % 2 == 1);
        }
    }

    /// The body's own present shape: a curve whose Eq. (10) angles at `s_h = s_h_m` are `psi`
    /// (joint k at index k−1), extended beyond the tail (below `s_h − 2n·l`) by `beyond_tail`.
    pub fn own_shape(psi: &[f64], link_length_m: f64, s_h_m: f64, beyond_tail: Curve) -> Curve {
        let l = link_length_m;
        let joints = psi.len();
        let n = joints.div_ceil(2);
        // Cells of length l starting at the tail end of the body, s = s_h − 2n·l.
        let start = s_h_m - 2.0 * n as f64 * l;
        let cells = 2 * n;
        let mut yaw = vec![0.0; cells];
        let mut pitch = vec![0.0; cells];
        for (k0, &p) in psi.iter().enumerate() {
            let k = k0 + 1;
            // Joint k's interval [s_k − l, s_k + l] covers cells (2n − k − 1) and (2n − k).
            let upper = cells - k;
            let target = if k % 2 == 1 { &mut yaw } else { &mut pitch };
            for c in [upper - 1, upper] {
                target[c] = -p / (2.0 * l);
            }
        }
        Curve {
            yaw: Profile::Table {
                start_m: start,
                cell_m: l,
                values_per_m: yaw,
            },
            pitch: Profile::Table {
                start_m: start,
                cell_m: l,
                values_per_m: pitch,
            },
            beyond: Some((start, Box::new(beyond_tail))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const L: f64 = 0.0985;

    #[test]
    fn serpenoid_joint_angles_match_closed_form() {
        // ψ_i = −∫ κ = 2α sin(ωl) sin(ω s_i + β) for κ = −αω sin(ωs + β).
        let (alpha, w, beta) = (0.6, 5.0, 0.3);
        let curve = Curve::planar(Profile::Serpenoid {
            amplitude_rad: alpha,
            spatial_frequency_rad_m: w,
            phase_rad: beta,
            bias_per_m: 0.0,
        });
        let mut psi = vec![0.0; 29];
        let s_h = 1.7;
        curve.joint_angles(s_h, L, 29, &mut psi);
        for (i0, p) in psi.iter().enumerate() {
            let i = i0 + 1;
            let expected = if i % 2 == 1 {
                2.0 * alpha * (w * L).sin() * (w * (s_h - i as f64 * L) + beta).sin()
            } else {
                0.0
            };
            assert!((p - expected).abs() < 1e-12, "joint {i}: {p} vs {expected}");
        }
        // Numerical quadrature of the profile agrees with the closed-form integral.
        let prof = &curve.yaw;
        let (a, b) = (0.2, 0.2 + 2.0 * L);
        let m = 2000;
        let quad: f64 = (0..m)
            .map(|k| prof.curvature(a + (k as f64 + 0.5) * (b - a) / m as f64) * (b - a) / m as f64)
            .sum();
        assert!((quad - prof.integral(a, b)).abs() < 1e-7);
    }

    #[test]
    fn straight_and_arc_give_constant_angles() {
        for curve in [
            Curve::planar(Profile::Zero),
            Curve::planar(Profile::Serpenoid {
                amplitude_rad: 0.0,
                spatial_frequency_rad_m: 1.0,
                phase_rad: 0.0,
                bias_per_m: 0.8,
            }),
        ] {
            // The joint angles do not change as the head advances along the curve.
            let mut first = vec![0.0; 29];
            curve.joint_angles(0.0, L, 29, &mut first);
            let mut goals = vec![0.0; 29];
            for step in 1..=20 {
                curve.joint_angles(-0.005 * step as f64, L, 29, &mut goals);
                for (a, b) in goals.iter().zip(&first) {
                    assert!((a - b).abs() < 1e-12);
                }
            }
        }
    }

    #[test]
    fn own_shape_reproduces_the_posture_and_propagates_it_backwards() {
        let psi: Vec<f64> = (0..29)
            .map(|k| 0.3 * (0.7 * k as f64).sin() * if k % 2 == 0 { 1.0 } else { 0.4 })
            .collect();
        let s_h = 2.0;
        let curve = Curve::own_shape(&psi, L, s_h, Curve::planar(Profile::Zero));
        let mut out = vec![0.0; 29];
        curve.joint_angles(s_h, L, 29, &mut out);
        for (a, b) in out.iter().zip(&psi) {
            assert!((a - b).abs() < 1e-12);
        }
        // Two links back along the curve (tail first): joint k now sits where joint k+2 was and
        // takes its angle; the last two joints enter the straight extension beyond the tail.
        curve.joint_angles(s_h - 2.0 * L, L, 29, &mut out);
        for k in 1..=27 {
            assert!((out[k - 1] - psi[k + 1]).abs() < 1e-12, "joint {k}");
        }
        assert!(out[27].abs() < 1e-12 && out[28].abs() < 1e-12);
    }
}
