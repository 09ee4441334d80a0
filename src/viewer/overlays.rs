//! Gizmos: swarm rings, goal outlines, trails, force vectors, contact flashes.

use std::collections::VecDeque;

use bevy::color::palettes::css;
use bevy::prelude::*;

use super::visuals::{GoalStar, SwarmColors, star_points, star_radius};
use super::{ViewerSettings, ViewerSystems};
use crate::plugin::{
    ContactKind, ContactStarted, MemberOf, Robot, RobotForces, SwarmClock, SwarmState,
};

/// Where a robot has been: a point every [`ViewerSettings::trail_every`] steps or more (one a
/// frame at most), none older than `trail_points × trail_every` steps.
#[derive(Component, Default)]
pub(crate) struct Trail(VecDeque<(u64, Vec2)>);

/// A contact that started, flashing for [`ViewerSettings::flash_seconds`].
struct Flash {
    at: Vec2,
    radius: f32,
    kind: ContactKind,
    since: f32,
}

/// Flashes still showing.
#[derive(Resource, Default)]
struct Flashes(Vec<Flash>);

const INTERNAL: Srgba = css::AQUA;
const GOAL: Srgba = css::GOLD;
const SWARM: Srgba = css::HOT_PINK;

pub(super) fn plugin(app: &mut App) {
    app.init_resource::<Flashes>().add_systems(
        Update,
        (record_trails, draw_swarm_rings, draw_trails, draw_forces, flash_contacts)
            .chain()
            .in_set(ViewerSystems::Draw),
    );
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
        let point = (clock.step, transform.translation.truncate());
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
    mut gizmos: Gizmos,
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
        let now = (clock.step, transform.translation.truncate());
        gizmos.linestrip_gradient_2d(trail.0.iter().copied().chain([now]).map(|(step, p)| {
            let age = clock.step.saturating_sub(step) as f32 / span;
            (p, color.with_alpha(0.5 * (1.0 - age).max(0.0)))
        }));
    }
}

/// Each swarm's centroid (a cross), its radius `R` (eq. 12) as a ring, and its goal star's
/// outline.
fn draw_swarm_rings(
    mut gizmos: Gizmos,
    colors: Res<SwarmColors>,
    swarms: Query<(Entity, &SwarmState)>,
    stars: Query<(&GoalStar, &Transform)>,
) {
    for (entity, state) in &swarms {
        if state.robots == 0 {
            continue;
        }
        let color = colors.get(entity);
        gizmos.circle_2d(state.centroid, state.radius, color.with_alpha(0.7)).resolution(96);
        gizmos.cross_2d(state.centroid, state.robot_radius.max(4.0), color);
        if state.arrived_at.is_some() {
            gizmos.circle_2d(state.centroid, state.radius + 6.0, Color::WHITE.with_alpha(0.5));
        }
    }
    for (star, transform) in &stars {
        let r = swarms.get(star.0).map_or(4.0, |(_, s)| star_radius(s.robot_radius));
        let at = transform.translation.truncate();
        let mut outline: Vec<Vec2> = star_points(r).into_iter().map(|p| p + at).collect();
        outline.push(outline[0]);
        gizmos.linestrip_2d(outline, Color::WHITE);
    }
}

fn draw_forces(
    mut gizmos: Gizmos,
    settings: Res<ViewerSettings>,
    robots: Query<(&Transform, &RobotForces, &Robot)>,
) {
    if !settings.show_forces {
        return;
    }
    for (transform, forces, robot) in &robots {
        let p = transform.translation.truncate();
        for (force, color) in
            [(forces.internal, INTERNAL), (forces.goal, GOAL), (forces.swarm, SWARM)]
        {
            let tip = force * settings.force_scale;
            if tip.length() > 0.5 {
                gizmos.arrow_2d(p, p + tip, color).with_tip_length(robot.radius);
            }
        }
    }
}

/// A ring that grows and fades where each true contact started.
#[allow(clippy::too_many_arguments)]
fn flash_contacts(
    mut gizmos: Gizmos,
    mut started: MessageReader<ContactStarted>,
    mut flashes: ResMut<Flashes>,
    settings: Res<ViewerSettings>,
    time: Res<Time<Real>>,
    robots: Query<(&Transform, &Robot)>,
    clock: Res<SwarmClock>,
    mut last_step: Local<u64>,
) {
    let now = time.elapsed_secs();
    if clock.step < *last_step {
        flashes.0.clear();
    }
    *last_step = clock.step;
    for contact in started.read() {
        let Ok((transform, robot)) = robots.get(contact.robot) else { continue };
        let p = transform.translation.truncate();
        let at = robots
            .get(contact.other)
            .map_or(p, |(other, _)| (p + other.translation.truncate()) / 2.0);
        flashes.0.push(Flash { at, radius: robot.radius, kind: contact.kind, since: now });
    }
    flashes.0.retain(|f| now - f.since < settings.flash_seconds);
    for flash in &flashes.0 {
        let age = (now - flash.since) / settings.flash_seconds.max(1e-3);
        let color = match flash.kind {
            ContactKind::Inter => css::RED,
            ContactKind::Intra => css::ORANGE,
            ContactKind::Obstacle | ContactKind::Wall => css::YELLOW,
        };
        let radius = flash.radius * (1.5 + 3.0 * age);
        gizmos.circle_2d(flash.at, radius, Color::from(color).with_alpha(1.0 - age));
        gizmos.circle_2d(flash.at, radius * 0.7, Color::WHITE.with_alpha(1.0 - age));
    }
}
