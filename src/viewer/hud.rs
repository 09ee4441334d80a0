//! The HUD (time, steps per second, contacts, arrivals) and the help overlay.

use std::collections::VecDeque;
use std::fmt::Write;

use bevy::prelude::*;

use super::{ViewerControls, ViewerSettings, ViewerSystems};
use crate::plugin::{ContactLedger, Swarm, SwarmClock, SwarmState};
use crate::scene::LiveScene;

#[derive(Component)]
struct HudText;

#[derive(Component)]
struct HelpPanel;

/// Steps seen at recent frames, for steps per second over the last second.
#[derive(Resource, Default)]
struct StepRate(VecDeque<(f32, u64)>);

pub(super) fn plugin(app: &mut App) {
    app.init_resource::<StepRate>()
        .add_systems(Startup, spawn_hud)
        .add_systems(Update, (update_hud, write_help, show_help).in_set(ViewerSystems::Draw));
}

const PANEL: Color = Color::srgba(0.0, 0.0, 0.0, 0.6);

/// The HUD's column, in logical pixels; the camera frames the field to its right.
pub(crate) const HUD_WIDTH: f32 = 210.0;

fn spawn_hud(mut commands: Commands) {
    commands.spawn((
        HudText,
        Name::new("hud"),
        Text::new(""),
        TextFont::from_font_size(15.0),
        TextColor(Color::WHITE),
        BackgroundColor(PANEL),
        Node {
            position_type: PositionType::Absolute,
            top: Val::Px(8.0),
            left: Val::Px(8.0),
            max_width: Val::Px(HUD_WIDTH - 16.0),
            padding: UiRect::all(Val::Px(8.0)),
            ..default()
        },
    ));
    commands.spawn((
        HelpPanel,
        Name::new("help"),
        Text::new(""),
        TextFont::from_font_size(17.0),
        TextColor(Color::WHITE),
        BackgroundColor(PANEL),
        Visibility::Hidden,
        Node {
            position_type: PositionType::Absolute,
            top: Val::Px(80.0),
            right: Val::Px(8.0),
            padding: UiRect::all(Val::Px(12.0)),
            ..default()
        },
    ));
}

#[allow(clippy::too_many_arguments)]
fn update_hud(
    mut hud: Query<&mut Text, With<HudText>>,
    clock: Res<SwarmClock>,
    ledger: Res<ContactLedger>,
    live: Option<Res<LiveScene>>,
    virtual_time: Res<Time<Virtual>>,
    real: Res<Time<Real>>,
    mut rate: ResMut<StepRate>,
    controls: Res<ViewerControls>,
    swarms: Query<(Entity, &Name, &SwarmState), With<Swarm>>,
) {
    let Ok(mut text) = hud.single_mut() else { return };
    let now = real.elapsed_secs();
    if rate.0.back().is_some_and(|&(_, step)| clock.step < step) {
        rate.0.clear();
    }
    rate.0.push_back((now, clock.step));
    while rate.0.len() > 2 && now - rate.0[0].0 > 1.0 {
        rate.0.pop_front();
    }
    let (t0, s0) = rate.0[0];
    let steps_per_second = if now > t0 { (clock.step - s0) as f32 / (now - t0) } else { 0.0 };

    // A narrow column: it sits left of the field (see `HUD_WIDTH`).
    let mut s = String::new();
    let _ = write!(s, "t {:.2}", clock.time);
    if let Some(live) = &live {
        let end = live.total_steps as f64 * f64::from(live.scene.time.dt);
        let _ = write!(s, " / {end:.2} s\nstep {} / {}", clock.step, live.total_steps);
    } else {
        let _ = write!(s, " s\nstep {}", clock.step);
    }
    let _ = write!(s, "\n{steps_per_second:.0} steps/s\nspeed x{}", virtual_time.relative_speed());
    if live.as_ref().is_some_and(|l| clock.step >= l.total_steps) {
        s.push_str("\nfinished");
    } else if virtual_time.is_paused() {
        s.push_str("\npaused");
    }
    let c = ledger.counts;
    let _ = write!(
        s,
        "\n\ncontacts\n  inter {}\n  intra {}\n  obstacle {}\n  wall {}\n\narrived",
        c.inter, c.intra, c.obstacle, c.wall
    );
    let mut swarms: Vec<_> = swarms.iter().collect();
    let order = |e: Entity| live.as_ref().and_then(|l| l.swarms.iter().position(|&s| s == e));
    swarms.sort_by_key(|&(e, ..)| (order(e), e));
    for (_, name, state) in swarms {
        match state.arrived_at {
            Some(at) => _ = write!(s, "\n  {name}: {at:.1} s"),
            None => _ = write!(s, "\n  {name}: -"),
        }
    }
    if let Some(key) = controls.help().into_iter().find(|(_, what)| *what == "this help") {
        let _ = write!(s, "\n\n{}: help", key.0);
    }
    if text.0 != s {
        text.0 = s;
    }
}

/// The help panel lists the bindings (again whenever they change).
fn write_help(controls: Res<ViewerControls>, mut panel: Query<&mut Text, With<HelpPanel>>) {
    if !controls.is_changed() {
        return;
    }
    let mut help = String::from("Controls\n\n");
    for (keys, what) in controls.help() {
        let _ = writeln!(help, "{keys:>8}   {what}");
    }
    for mut text in &mut panel {
        text.0.clone_from(&help);
    }
}

fn show_help(settings: Res<ViewerSettings>, mut panel: Query<&mut Visibility, With<HelpPanel>>) {
    if !settings.is_changed() {
        return;
    }
    for mut visibility in &mut panel {
        visibility.set_if_neq(if settings.show_help {
            Visibility::Inherited
        } else {
            Visibility::Hidden
        });
    }
}
