//! Trails (the rest of the gizmos are the debug overlay's, [`crate::debug`]).

use std::collections::VecDeque;

use bevy::prelude::*;

use super::{ViewerSettings, ViewerSystems};
use crate::debug::{SwarmColors, SwarmGizmos};
use crate::dim::{Vect, position};
use crate::plugin::{MemberOf, Robot, SwarmClock};

/// Where a robot has been: a point every [`ViewerSettings::trail_every`] steps or more (one a
/// frame at most), none older than `trail_points × trail_every` steps.
#[derive(Component, Default)]
pub(crate) struct Trail(VecDeque<(u64, Vect)>);

pub(super) fn plugin(app: &mut App) {
    app.add_systems(Update, (record_trails, draw_trails).chain().in_set(ViewerSystems::Draw));
}

fn record_trails(
    mut commands: Commands,
    settings: Res<ViewerSettings>,
    clock: Res<SwarmClock>,
    mut last: Local<Option<u64>>,
    mut robots: Query<(Entity, &Transform, Option<&mut Trail>), With<Robot>>,
) {
    let restarted = last.is_some_and(|l| clock.step < l);
    let every = settings.trail_every.max(1);
    let due = last.is_none_or(|l| clock.step >= l + every);
    if !(due || restarted) || settings.trail_points == 0 {
        return;
    }
    *last = Some(clock.step);
    let span = settings.trail_points as u64 * every;
    for (entity, transform, trail) in &mut robots {
        let point = (clock.step, position(transform.translation));
        match trail {
            Some(mut trail) => {
                if restarted {
                    trail.0.clear();
                }
                trail.0.push_back(point);
                while trail.0.front().is_some_and(|&(s, _)| clock.step - s > span) {
                    trail.0.pop_front();
                }
            }
            None => {
                commands.entity(entity).insert(Trail(VecDeque::from([point])));
            }
        }
    }
}

fn draw_trails(
    mut gizmos: Gizmos<SwarmGizmos>,
    settings: Res<ViewerSettings>,
    clock: Res<SwarmClock>,
    colors: Res<SwarmColors>,
    robots: Query<(&Trail, &Transform, &MemberOf)>,
) {
    let span = (settings.trail_points as u64 * settings.trail_every.max(1)).max(1) as f32;
    for (trail, transform, member) in &robots {
        if trail.0.is_empty() {
            continue;
        }
        let color = colors.get(member.0);
        let now = (clock.step, position(transform.translation));
        let points = trail.0.iter().copied().chain([now]).map(|(step, p)| {
            let age = clock.step.saturating_sub(step) as f32 / span;
            (p, color.with_alpha(0.5 * (1.0 - age).max(0.0)))
        });
        #[cfg(not(feature = "dim3"))]
        gizmos.linestrip_gradient_2d(points);
        #[cfg(feature = "dim3")]
        gizmos.linestrip_gradient(points);
    }
}
