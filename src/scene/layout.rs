//! Spawn layouts: where a swarm's robots start.

use bevy::math::Vec2;

use super::{Spawn, SplitMix64};

/// Start positions for `n` robots of radius `radius`, or a sentence saying why they can't
/// be placed.
pub(crate) fn positions(
    spawn: &Spawn,
    n: usize,
    radius: f32,
    rng: &mut SplitMix64,
) -> Result<Vec<Vec2>, String> {
    match spawn {
        &Spawn::Grid { center, spacing } => {
            let side = (n as f64).sqrt().ceil().max(1.0) as usize;
            let rows = n.div_ceil(side);
            let origin = Vec2::from(center)
                - Vec2::new((side - 1) as f32, (rows - 1) as f32) * spacing / 2.0;
            Ok((0..n)
                .map(|k| origin + Vec2::new((k % side) as f32, (k / side) as f32) * spacing)
                .collect())
        }
        &Spawn::Disc { center, radius: disc } => {
            // Vogel's sunflower: evenly spread, deterministic.
            let golden = std::f32::consts::PI * (3.0 - 5.0f32.sqrt());
            Ok((0..n)
                .map(|k| {
                    let r = if n == 1 { 0.0 } else { disc * ((k as f32 + 0.5) / n as f32).sqrt() };
                    let a = k as f32 * golden;
                    Vec2::from(center) + Vec2::new(a.cos(), a.sin()) * r
                })
                .collect())
        }
        &Spawn::Random { center, radius: disc } => {
            let min = 3.0 * radius;
            let draw = || {
                let r = disc * rng.unit().sqrt();
                let a = std::f32::consts::TAU * rng.unit();
                Some(Vec2::from(center) + Vec2::new(a.cos(), a.sin()) * r)
            };
            super::place_apart(n, min, draw).ok_or_else(|| {
                format!(
                    "cannot place {n} robots at least {min} apart (three radii) in a disc of radius {disc}: \
                     make the disc larger"
                )
            })
        }
        Spawn::Points(points) => {
            if points.len() != n {
                return Err(format!("lists {} points for {n} robots", points.len()));
            }
            Ok(points.iter().map(|&p| Vec2::from(p)).collect())
        }
    }
}
