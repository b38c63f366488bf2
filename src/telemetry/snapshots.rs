//! The report's snapshots: the top view at each phase transition and at the end of the run,
//! each zoomed to the robot and the door of that moment (a metre grid gives the scale), so the
//! body is drawn at a readable size whatever the size of the world.

use std::fmt::Write as _;

use super::record::{TickRecord, WorldInfo};
use super::report::{body_of, grid_svg, points_attr, world_svg};
use super::svg::escape;
use super::Telemetry;

/// Margin around the robot and the door in a snapshot (m).
const MARGIN_M: f64 = 0.15;
/// The larger side of a snapshot (px).
const SIZE_PX: f64 = 280.0;

/// The view box `(x0, y0, w, h)` in SVG units (y down) around the body of `tick` and the door
/// leaf at its opening of that tick.
fn zoom_box(tick: &TickRecord, world: &WorldInfo) -> (f64, f64, f64, f64) {
    let mut points: Vec<[f64; 2]> = body_of(tick).iter().map(|p| [p[0], p[1]]).collect();
    if let Some(d) = &world.door {
        let angle = tick
            .truth
            .as_ref()
            .and_then(|tr| tr.door_angle_rad)
            .unwrap_or(0.0);
        let a = angle * d.opening_sign;
        let (c, s) = (a.cos(), a.sin());
        let dir = [
            d.closed_direction[0] * c - d.closed_direction[1] * s,
            d.closed_direction[0] * s + d.closed_direction[1] * c,
        ];
        points.push(d.hinge);
        points.push([
            d.hinge[0] + d.width_m * dir[0],
            d.hinge[1] + d.width_m * dir[1],
        ]);
    }
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for p in points
        .iter()
        .filter(|p| p[0].is_finite() && p[1].is_finite())
    {
        x0 = x0.min(p[0]);
        x1 = x1.max(p[0]);
        y0 = y0.min(p[1]);
        y1 = y1.max(p[1]);
    }
    if x0 > x1 {
        return (-1.0, -1.0, 2.0, 2.0);
    }
    let (w, h) = (x1 - x0 + 2.0 * MARGIN_M, y1 - y0 + 2.0 * MARGIN_M);
    (x0 - MARGIN_M, -(y1 + MARGIN_M), w, h)
}

/// One snapshot: the zoomed top view of `tick` with its caption.
fn snapshot(tick: &TickRecord, world: &WorldInfo, caption: &str) -> String {
    let (x0, y0, w, h) = zoom_box(tick, world);
    let px_per_m = SIZE_PX / w.max(h);
    let head = body_of(tick).first().copied().unwrap_or_default();
    let mut s = String::new();
    let _ = write!(
        s,
        r##"<figure><svg class="snap" xmlns="http://www.w3.org/2000/svg" width="{:.0}" height="{:.0}" viewBox="{x0:.3} {y0:.3} {w:.3} {h:.3}">{}{}<polyline fill="none" stroke="#1f77b4" stroke-width="{:.4}" stroke-linejoin="round" points="{}"/><circle r="{:.4}" fill="#1f3f77" cx="{:.4}" cy="{:.4}"/></svg><figcaption>{}</figcaption></figure>"##,
        w * px_per_m,
        h * px_per_m,
        grid_svg(x0, y0, w, h, px_per_m, "y"),
        world_svg(world, tick.truth.as_ref().and_then(|tr| tr.door_angle_rad)),
        6.0 / px_per_m,
        points_attr(body_of(tick), false),
        4.0 / px_per_m,
        head[0],
        -head[1],
        escape(caption)
    );
    s
}

/// The snapshots at the phase transitions (`phases`: time and name of each phase entered) and
/// the final state, as an HTML section.
pub(super) fn snapshots_section(tel: &Telemetry, phases: &[(f64, String)]) -> String {
    let mut s = String::from(
        "<h3>Snapshots at the phase transitions and at the end</h3><p class=\"note\">Each zoomed to the robot and the door (grid in metres); blue: the body, dark dot: the head tip, brown: the door leaf.</p><div class=\"snaps\">",
    );
    for (t, name) in phases {
        if let Some(tick) = tel.ticks.iter().find(|k| k.t >= *t) {
            s.push_str(&snapshot(
                tick,
                &tel.header.world,
                &format!("{name} at {t:.1} s"),
            ));
        }
    }
    if let Some(last) = tel.ticks.last() {
        let outcome = tel
            .summary
            .as_ref()
            .map_or("cut short".to_string(), |s| s.outcome.to_string());
        let caption = format!("final state at {:.1} s ({outcome})", last.t);
        s.push_str(&snapshot(last, &tel.header.world, &caption));
    }
    s.push_str("</div>");
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::telemetry::record::{DoorInfo, SegmentInfo};

    fn tick(body: Vec<[f64; 3]>) -> TickRecord {
        TickRecord {
            estimate_body: body,
            ..TickRecord::default()
        }
    }

    /// The `viewBox` of every snapshot `<svg>` of a report section, as `(x0, y0, w, h)`.
    fn view_boxes(section: &str) -> Vec<[f64; 4]> {
        section
            .split("<svg class=\"snap\"")
            .skip(1)
            .map(|svg| {
                let v = svg.split("viewBox=\"").nth(1).unwrap();
                let nums: Vec<f64> = v[..v.find('"').unwrap()]
                    .split_whitespace()
                    .map(|n| n.parse().unwrap())
                    .collect();
                [nums[0], nums[1], nums[2], nums[3]]
            })
            .collect()
    }

    /// The report's snapshots each frame the body of their tick (not the whole world: a wall
    /// 20 m long stays out of view), one at each phase entered and one of the final state.
    #[test]
    fn each_snapshot_is_zoomed_to_its_tick_and_the_final_state_is_drawn() {
        let world = WorldInfo {
            segments: vec![SegmentInfo {
                kind: "wall".into(),
                a: [-10.0, 5.0],
                b: [10.0, 5.0],
                height_m: 1.0,
            }],
            door: None,
            placement_error: None,
        };
        let at = |t: f64, phase: &str, x: f64| TickRecord {
            t,
            phase: phase.into(),
            estimate_body: vec![[x, 0.1, 0.0], [x - 1.0, -0.2, 0.0]],
            ..TickRecord::default()
        };
        let tel = Telemetry {
            header: crate::telemetry::record::Header {
                schema_version: 1,
                mission: "m".into(),
                backend: "sim".into(),
                robot: crate::telemetry::record::RobotInfo {
                    name: "r".into(),
                    n: 2,
                    n_h: 0,
                    link_length_m: 0.1,
                    wheel_radius_m: 0.04,
                    body_radius_m: 0.04,
                    joint_limits_rad: vec![],
                    joint_thresholds_rad: vec![],
                },
                world,
                t_s: 0.01,
                w_v: [1.0; 3],
                phases: vec!["a".into(), "b".into()],
                forces: false,
            },
            ticks: vec![at(0.0, "a", 0.0), at(1.0, "b", 2.0), at(2.0, "b", 3.0)],
            summary: None,
        };
        let phases = [(0.0, "a".to_string()), (1.0, "b".to_string())];
        let section = snapshots_section(&tel, &phases);
        let boxes = view_boxes(&section);
        assert_eq!(boxes.len(), 3, "two phases and the final state");
        assert!(
            section.contains("final state at 2.0 s (cut short)"),
            "{section}"
        );
        // Body from x - 1 to x, y from -0.2 to 0.1, and the margin; y is drawn downwards.
        for (b, x) in boxes.iter().zip([0.0, 2.0, 3.0]) {
            let want = [
                x - 1.0 - MARGIN_M,
                -(0.1 + MARGIN_M),
                1.0 + 2.0 * MARGIN_M,
                0.3 + 2.0 * MARGIN_M,
            ];
            for (g, w) in b.iter().zip(want) {
                assert!((g - w).abs() < 1e-3, "{b:?} vs {want:?}");
            }
        }
    }

    #[test]
    fn the_zoom_box_holds_the_body_and_the_door_and_not_the_far_walls() {
        let world = WorldInfo {
            segments: vec![SegmentInfo {
                kind: "wall".into(),
                a: [0.0, -10.0],
                b: [0.0, 10.0],
                height_m: 1.0,
            }],
            door: Some(DoorInfo {
                hinge: [0.0, 0.0],
                closed_direction: [0.0, 1.0],
                opening_sign: 1.0,
                width_m: 0.47,
                height_m: 0.62,
                knob_height_m: 0.25,
                described: None,
            }),
            placement_error: None,
        };
        let t = tick(vec![[0.5, 0.2, 0.0], [1.2, -0.3, 0.0]]);
        let (x0, y0, w, h) = zoom_box(&t, &world);
        // x from the hinge (0) to the body's 1.2, y from -0.3 to the leaf's free end 0.47.
        assert!(
            (x0 - (0.0 - MARGIN_M)).abs() < 1e-12 && (w - (1.2 + 2.0 * MARGIN_M)).abs() < 1e-12
        );
        assert!(
            (y0 - -(0.47 + MARGIN_M)).abs() < 1e-12 && (h - (0.77 + 2.0 * MARGIN_M)).abs() < 1e-12
        );
    }
}
