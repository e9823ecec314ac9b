//! The dynamic programme of the tool-axis search: one candidate angle per knot, chosen for
//! the fewest bad nodes and joint jumps, then the largest bottleneck score, then the least
//! rotation and change (see the parent module's docs).

use super::{Knot, Node, ToolAxisParams};
use crate::params::Params;

/// The largest difference of one joint between `a` and `b`.
fn joint_distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// The largest index change allowed between a knot and the next, `step_m` apart.
pub(super) fn max_index_step(axis: &ToolAxisParams, step_m: f64) -> usize {
    let r = (axis.max_rate_rad_per_m * step_m / axis.grid_step_rad + 1e-9).floor();
    if r.is_finite() && r >= 0.0 {
        r.min(1e6) as usize
    } else {
        0
    }
}

/// The value of a profile prefix: `(bad, bottleneck, cost)`; see the module docs.
#[derive(Debug, Clone, Copy)]
struct Value {
    bad: u32,
    bottleneck: f64,
    cost: u64,
}

impl Value {
    /// Fewer bad nodes, then a larger bottleneck, then a lower cost.
    fn better_than(&self, other: &Value) -> bool {
        if self.bad != other.bad {
            return self.bad < other.bad;
        }
        if self.bottleneck != other.bottleneck {
            return self.bottleneck > other.bottleneck;
        }
        self.cost < other.cost
    }
}

/// The dynamic programme over the knots: one candidate index per knot.
pub(super) fn best_profile(
    knots: &[Knot],
    nodes: &[Vec<Node>],
    angles: &[f64],
    axis: &ToolAxisParams,
    params: &Params,
) -> Vec<usize> {
    let c = angles.len();
    let h = c / 2;
    let mut values: Vec<Value> = (0..c)
        .map(|i| {
            let (bad, score) = node_value(nodes, i, 0);
            Value {
                bad,
                bottleneck: score,
                cost: i.abs_diff(h) as u64,
            }
        })
        .collect();
    let mut pred: Vec<Vec<u32>> = Vec::with_capacity(knots.len());
    pred.push(vec![0; c]);
    for k in 1..knots.len() {
        let (next, back) = transition(knots, nodes, &values, k, (axis, params));
        values = next;
        pred.push(back);
    }
    let mut end = 0;
    for i in 1..c {
        if values[i].better_than(&values[end]) {
            end = i;
        }
    }
    let mut choice = vec![0usize; knots.len()];
    let mut i = end;
    for k in (0..knots.len()).rev() {
        choice[k] = i;
        i = pred[k][i] as usize;
    }
    choice
}

/// `(bad, score)` of candidate `i` at knot `k`: `(0, score)` for a solved node, else
/// `(1, inf)`.
fn node_value(nodes: &[Vec<Node>], i: usize, k: usize) -> (u32, f64) {
    let n = &nodes[i][k];
    if n.ok {
        (0, n.score)
    } else {
        (1, f64::INFINITY)
    }
}

/// One step of the programme, from the values of the prefixes ending at knot `k - 1` to those
/// ending at knot `k`: for every candidate the best predecessor within the rate bound (a joint
/// jump beyond the follower's joint-step bound counts as bad), and that predecessor.
fn transition(
    knots: &[Knot],
    nodes: &[Vec<Node>],
    values: &[Value],
    k: usize,
    (axis, params): (&ToolAxisParams, &Params),
) -> (Vec<Value>, Vec<u32>) {
    let c = values.len();
    let h = c / 2;
    let r = max_index_step(axis, knots[k].step_m);
    let max_joint = params.max_joint_step_rad * knots[k].samples as f64;
    let mut next = Vec::with_capacity(c);
    let mut back = vec![0u32; c];
    for (i, slot) in back.iter_mut().enumerate() {
        let (bad, score) = node_value(nodes, i, k);
        let lo = i.saturating_sub(r);
        let hi = (i + r).min(c - 1);
        let mut best: Option<(Value, usize)> = None;
        for p in lo..=hi {
            let prev = &values[p];
            let jump = !knots[k].joint_move
                && nodes[p][k - 1].ok
                && nodes[i][k].ok
                && joint_distance(&nodes[p][k - 1].q, &nodes[i][k].q) > max_joint;
            let v = Value {
                bad: prev.bad + bad + u32::from(jump),
                bottleneck: prev.bottleneck.min(score),
                cost: prev.cost + (i.abs_diff(h) + i.abs_diff(p)) as u64,
            };
            if best.as_ref().is_none_or(|(b, _)| v.better_than(b)) {
                best = Some((v, p));
            }
        }
        // lo..=hi always holds i itself.
        let (v, p) = best.unwrap_or((
            Value {
                bad: u32::MAX,
                bottleneck: f64::NEG_INFINITY,
                cost: u64::MAX,
            },
            i,
        ));
        next.push(v);
        *slot = p as u32;
    }
    (next, back)
}
