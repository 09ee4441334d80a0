use nalgebra::{SVector, Vector2};

use crate::dim::{Coords, NaVect, from_planar};
use pathfinding::prelude::{Matrix, kuhn_munkres_min};
use serde::{Deserialize, Serialize};

/// A shape a swarm holds: its robots keep the template's pair distances as their per-pair
/// desired distances `σ*_ij` (the paper's `σ*_ij`, eq. 4). Angles are in degrees.
///
/// In 3-D (`bevy_fuzzy_swarm3d`) `Ring`, `Line` and `Wedge` lie horizontal, `Lattice` is a
/// face-centred cubic lattice, `Shell` is points on a sphere, and `Points` take `(x, y, z)`.
///
/// The template is scaled so that its nearest two points are the swarm's desired distance
/// apart. The internal force depends only on distances, so a formation is held up to a turn
/// and a shift: `Line`'s angle only lays the template over the spawn for the slot assignment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Formation {
    /// A hexagonal lattice (face-centred cubic in 3-D), the points nearest its centre.
    Lattice,
    /// Evenly spaced on a circle.
    Ring,
    /// Evenly spaced on a line at `angle` to the x axis.
    Line {
        /// Its direction, degrees from the x axis.
        angle: f32,
    },
    /// A V: one robot at the apex, the others alternating between two arms `angle` apart.
    Wedge {
        /// The opening angle between the arms, degrees.
        angle: f32,
    },
    /// These points (any unit; scaled like the others).
    Points(Vec<Coords>),
    /// Evenly spread on a sphere (a spherical Fibonacci lattice): a drone show's ball.
    #[cfg(feature = "dim3")]
    Shell,
}

/// The `n` template points of `formation`, centred on the origin and scaled so that the
/// nearest two are `desired` apart (`Points` with fewer than `n` points repeats none: the
/// template is then the points given). One point is the origin.
pub fn formation_template(formation: &Formation, n: usize, desired: f32) -> Vec<NaVect> {
    let flat = |points: Vec<Vector2<f32>>| points.iter().map(from_planar).collect();
    let unit: Vec<NaVect> = match formation {
        Formation::Lattice => lattice(n),
        Formation::Ring => {
            let step = std::f32::consts::TAU / n.max(1) as f32;
            flat(
                (0..n)
                    .map(|k| Vector2::new((k as f32 * step).cos(), (k as f32 * step).sin()))
                    .collect(),
            )
        }
        Formation::Line { angle } => {
            let d = Vector2::new(angle.to_radians().cos(), angle.to_radians().sin());
            flat((0..n).map(|k| d * k as f32).collect())
        }
        Formation::Wedge { angle } => {
            let half = (angle / 2.0).to_radians();
            // The apex leads along +x; the arms trail back at ±half.
            let (left, right) =
                (Vector2::new(-half.cos(), half.sin()), Vector2::new(-half.cos(), -half.sin()));
            flat(
                (0..n)
                    .map(|k| {
                        let level = k.div_ceil(2) as f32;
                        if k % 2 == 1 { left * level } else { right * level }
                    })
                    .collect(),
            )
        }
        Formation::Points(points) => {
            points.iter().take(n).map(|&p| crate::dim::to_na(p.into())).collect()
        }
        #[cfg(feature = "dim3")]
        Formation::Shell => shell(n),
    };
    if unit.is_empty() {
        return unit;
    }
    let centre = unit.iter().sum::<NaVect>() / unit.len() as f32;
    let mut nearest = f32::INFINITY;
    for i in 0..unit.len() {
        for j in i + 1..unit.len() {
            nearest = nearest.min((unit[i] - unit[j]).norm());
        }
    }
    let scale = if nearest.is_finite() && nearest > 0.0 { desired / nearest } else { 1.0 };
    unit.iter().map(|p| (p - centre) * scale).collect()
}

/// The `n` points of a unit hexagonal lattice nearest the origin (ties broken by angle, so
/// the choice is fixed).
#[cfg(not(feature = "dim3"))]
fn lattice(n: usize) -> Vec<NaVect> {
    let rings = ((n as f32).sqrt() as i32) + 2;
    let mut points = Vec::new();
    for a in -rings..=rings {
        for b in -rings..=rings {
            let p = Vector2::new(a as f32 + 0.5 * b as f32, b as f32 * 0.75f32.sqrt());
            points.push(p);
        }
    }
    points.sort_by(|p, q| {
        let key = |v: &Vector2<f32>| (v.norm_squared(), v.y.atan2(v.x));
        key(p).partial_cmp(&key(q)).unwrap_or(std::cmp::Ordering::Equal)
    });
    points.truncate(n);
    points
}

/// The `n` points of a unit face-centred cubic lattice (the densest packing: each point has
/// twelve nearest neighbours) nearest the origin; ties broken by height, then by angle.
#[cfg(feature = "dim3")]
fn lattice(n: usize) -> Vec<NaVect> {
    let rings = ((n as f32).cbrt() as i32) + 2;
    let mut points = Vec::new();
    for a in -rings..=rings {
        for b in -rings..=rings {
            for c in (-rings..=rings).filter(|c| (a + b + c).rem_euclid(2) == 0) {
                points.push(NaVect::new(a as f32, b as f32, c as f32));
            }
        }
    }
    points.sort_by(|p, q| {
        let key = |v: &NaVect| (v.norm_squared(), v.z, v.y.atan2(v.x));
        key(p).partial_cmp(&key(q)).unwrap_or(std::cmp::Ordering::Equal)
    });
    points.truncate(n);
    points
}

/// `n` points evenly spread on the unit sphere: a spherical Fibonacci lattice, from the
/// south pole up, a golden angle apart in longitude.
#[cfg(feature = "dim3")]
fn shell(n: usize) -> Vec<NaVect> {
    let golden = std::f32::consts::PI * (3.0 - 5.0f32.sqrt());
    (0..n)
        .map(|k| {
            let z = -1.0 + (2.0 * k as f32 + 1.0) / n as f32;
            let r = (1.0 - z * z).max(0.0).sqrt();
            let a = k as f32 * golden;
            NaVect::new(r * a.cos(), r * a.sin(), z)
        })
        .collect()
}

/// Above this many robots the slot assignment is greedy instead of optimal (the optimal one
/// is cubic in the number of robots).
pub const OPTIMAL_ASSIGNMENT_UP_TO: usize = 300;

/// Which template point each robot takes: `slots[i]` is robot `i`'s point. The template is
/// laid over the robots' centroid; up to [`OPTIMAL_ASSIGNMENT_UP_TO`] robots the assignment
/// minimises the summed squared distances (Kuhn–Munkres), beyond it each robot in turn takes
/// the nearest free point. Deterministic. `template` must be as long as `positions`.
pub fn assign_slots<const D: usize>(
    positions: &[SVector<f32, D>],
    template: &[SVector<f32, D>],
) -> Vec<usize> {
    let n = positions.len().min(template.len());
    if n == 0 {
        return Vec::new();
    }
    let centre = positions[..n].iter().sum::<SVector<f32, D>>() / n as f32;
    let cost =
        |i: usize, k: usize| ((positions[i] - centre - template[k]).norm_squared() * 16.0) as i64;
    if n <= OPTIMAL_ASSIGNMENT_UP_TO {
        let weights = Matrix::from_fn(n, n, |(i, k)| cost(i, k));
        return kuhn_munkres_min(&weights).1;
    }
    let mut taken = vec![false; n];
    (0..n)
        .map(|i| {
            let k = (0..n).filter(|&k| !taken[k]).min_by_key(|&k| (cost(i, k), k)).expect("n free");
            taken[k] = true;
            k
        })
        .collect()
}
