//! Drawing the cases: case `i`'s values depend only on the seed and `i`.
//!
//! Every (seed, case, variable) triple seeds its own SplitMix64 stream through a 64-bit hash of
//! the three (a counter-based draw), so a case is the same whichever process, thread or order
//! draws it, and adding cases never changes the earlier ones. Grids are indexed by `i`
//! (product: mixed radix, the last variable fastest, wrapping when `samples` exceeds the grid;
//! one at a time: the variables' values in turn). Derived fields are Rhai expressions over the
//! case's variables (and `nominal`, the file's value of the derived field), evaluated in order.

use std::collections::BTreeMap;

use serde_yaml::Value;

use super::path::as_number;
use super::spec::{Derived, Design, Source, Sweep, Variable};
use crate::backend::sim::rng::SplitMix64;

/// One case's values: every variable (drawn, or nominal when not swept in this case) and every
/// derived field, by name.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    pub index: u64,
    /// In the order of the sweep file: variables, then derived fields.
    pub values: Vec<(String, Value)>,
    /// Names of the variables this case sets (all of them except in one-at-a-time designs).
    pub set: Vec<String>,
}

impl Case {
    /// The values as a name → value map (for JSON).
    pub fn map(&self) -> BTreeMap<String, Value> {
        self.values.iter().cloned().collect()
    }
}

/// SplitMix64's finaliser as a hash.
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The stream of variable `k` in case `i` of a sweep with `seed`.
fn stream(seed: u64, i: u64, k: u64) -> SplitMix64 {
    let key = mix(mix(mix(seed ^ 0x5eed) ^ i.wrapping_mul(0x9E37_79B9_7F4A_7C15)) ^ k);
    SplitMix64::new(key)
}

fn draw(source: &Source, rng: &mut SplitMix64, grid_index: Option<usize>) -> Value {
    match source {
        Source::Values(v) => v[grid_index.unwrap_or(0) % v.len()].clone(),
        Source::Uniform { lo, hi } => Value::from(lo + (hi - lo) * rng.next_open01()),
        Source::Normal { mean, sd } => Value::from(mean + sd * rng.next_gaussian()),
        Source::Choice(v) => {
            let j = ((rng.next_open01() * v.len() as f64) as usize).min(v.len() - 1);
            v[j].clone()
        }
    }
}

/// Grid position of each grid variable in case `i` (product design).
fn product_indices(vars: &[Variable], i: u64) -> Vec<Option<usize>> {
    let mut rest = i;
    let mut out = vec![None; vars.len()];
    for (k, v) in vars.iter().enumerate().rev() {
        if let Source::Values(x) = &v.source {
            let n = x.len() as u64;
            out[k] = Some((rest % n) as usize);
            rest /= n;
        }
    }
    out
}

/// The variable swept in case `i` of a one-at-a-time design, and its value index.
fn one_at_a_time(vars: &[Variable], i: u64, size: u64) -> (usize, usize) {
    let mut rest = i % size.max(1);
    for (k, v) in vars.iter().enumerate() {
        if let Source::Values(x) = &v.source {
            let n = x.len() as u64;
            if rest < n {
                return (k, rest as usize);
            }
            rest -= n;
        }
    }
    (0, 0)
}

/// Draws case `i` and evaluates its derived fields; an error names the derived field.
pub fn case(sweep: &Sweep, i: u64) -> Result<Case, String> {
    let vars = &sweep.variables;
    let mut values = Vec::with_capacity(vars.len() + sweep.derived.len());
    let mut set = Vec::new();
    match sweep.design {
        Design::Product => {
            let grid = product_indices(vars, i);
            for (k, v) in vars.iter().enumerate() {
                let mut rng = stream(sweep.seed, i, k as u64);
                values.push((v.name.clone(), draw(&v.source, &mut rng, grid[k])));
                set.push(v.name.clone());
            }
        }
        Design::OneAtATime => {
            let (which, j) = one_at_a_time(vars, i, sweep.grid_size());
            for (k, v) in vars.iter().enumerate() {
                if k == which {
                    let mut rng = stream(sweep.seed, i, k as u64);
                    values.push((v.name.clone(), draw(&v.source, &mut rng, Some(j))));
                    set.push(v.name.clone());
                } else {
                    values.push((v.name.clone(), v.nominal.clone().unwrap_or(Value::Null)));
                }
            }
        }
    }
    for d in &sweep.derived {
        let v = evaluate(d, &values)?;
        values.push((d.name.clone(), v));
    }
    Ok(Case {
        index: i,
        values,
        set,
    })
}

fn to_dynamic(v: &Value) -> rhai::Dynamic {
    match v {
        Value::Bool(b) => (*b).into(),
        Value::String(s) => s.clone().into(),
        Value::Number(n) if n.is_i64() => n.as_i64().map(rhai::Dynamic::from).unwrap_or_default(),
        _ => as_number(v).map(rhai::Dynamic::from).unwrap_or_default(),
    }
}

fn from_dynamic(d: &rhai::Dynamic) -> Option<Value> {
    if let Ok(x) = d.as_float() {
        return x.is_finite().then(|| Value::from(x));
    }
    if let Ok(x) = d.as_int() {
        return Some(Value::from(x));
    }
    if let Ok(b) = d.as_bool() {
        return Some(Value::Bool(b));
    }
    d.clone()
        .into_immutable_string()
        .ok()
        .map(|s| Value::String(s.to_string()))
}

/// The engine of derived expressions: arithmetic and the math functions, no I/O, bounded.
fn engine() -> rhai::Engine {
    use rhai::packages::Package;
    let mut e = rhai::Engine::new_raw();
    e.register_global_module(rhai::packages::BasicMathPackage::new().as_shared_module());
    e.register_global_module(rhai::packages::ArithmeticPackage::new().as_shared_module());
    e.register_global_module(rhai::packages::LogicPackage::new().as_shared_module());
    e.set_max_operations(100_000);
    e.set_max_expr_depths(64, 64);
    e
}

fn evaluate(d: &Derived, values: &[(String, Value)]) -> Result<Value, String> {
    let mut scope = rhai::Scope::new();
    for (n, v) in values {
        scope.push_constant(n.as_str(), to_dynamic(v));
    }
    if let Some(x) = d.nominal {
        scope.push_constant("nominal", x);
    }
    let out = engine()
        .eval_expression_with_scope::<rhai::Dynamic>(&mut scope, &d.expr)
        .map_err(|e| format!("derived `{}` (line {}): {e}", d.field, d.line))?;
    from_dynamic(&out).ok_or_else(|| {
        format!(
            "derived `{}` (line {}): `{}` gave {out}, not a finite number, a string or a boolean",
            d.field, d.line, d.expr
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn sweep(body: &str) -> Sweep {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("missions");
        let text = format!("mission: tail_transport.yaml\n{body}");
        Sweep::from_str(&text, &dir.join("sweep.yaml"))
            .map_err(|e| e.to_string())
            .expect("sweep")
            .0
    }

    #[test]
    fn a_case_depends_only_on_the_seed_and_its_index() {
        let s = sweep(
            "samples: 50\nseed: 7\nvary:\n  - { field: \"params.k_p[0]\", uniform: [0.2, 0.8] }\n  - { name: g, normal: { mean: 1.0, sd: 0.1 } }\n  - { name: c, choice: [a, b, c] }\n",
        );
        let all: Vec<Case> = (0..50).map(|i| case(&s, i).unwrap()).collect();
        // Drawn backwards, singly: the same values.
        for i in (0..50).rev() {
            assert_eq!(case(&s, i).unwrap(), all[i as usize]);
        }
        let k: Vec<f64> = all
            .iter()
            .map(|c| c.values[0].1.as_f64().unwrap())
            .collect();
        assert!(k.iter().all(|x| (0.2..=0.8).contains(x)));
        let distinct: std::collections::BTreeSet<u64> = k.iter().map(|x| x.to_bits()).collect();
        assert_eq!(distinct.len(), 50);
        // Another seed, other values; the choice takes every option.
        let t = Sweep {
            seed: 8,
            ..s.clone()
        };
        assert_ne!(case(&t, 3).unwrap().values, all[3].values);
        for opt in ["a", "b", "c"] {
            assert!(all.iter().any(|c| c.values[2].1.as_str() == Some(opt)));
        }
    }

    #[test]
    fn grids_combine_or_go_one_at_a_time_and_derived_fields_follow() {
        let s = sweep(
            "vary:\n  - { field: \"params.k_p[0]\", values: [0.1, 0.2] }\n  - { name: w, values: [1.0, 2.0, 3.0] }\nderive:\n  - { field: params.k_v, expr: \"w * 10.0 + params_k_p_0\" }\n",
        );
        assert_eq!(s.samples, 6);
        let c = case(&s, 4).unwrap();
        assert_eq!(c.values[0].1.as_f64(), Some(0.2));
        assert_eq!(c.values[1].1.as_f64(), Some(2.0));
        assert_eq!(c.values[2], ("params_k_v".to_string(), Value::from(20.2)));
        let o = sweep(
            "design: one_at_a_time\nvary:\n  - { field: \"params.k_p[0]\", values: [0.1, 0.2] }\n  - { name: w, values: [1.0, 2.0, 3.0], nominal: 0.0 }\n",
        );
        assert_eq!(o.samples, 5);
        let c = case(&o, 3).unwrap();
        // k_p keeps the file's 0.5, w takes its second value.
        assert_eq!(c.values[0].1.as_f64(), Some(0.5));
        assert_eq!(c.values[1].1.as_f64(), Some(2.0));
        assert_eq!(c.set, vec!["w".to_string()]);
    }
}
