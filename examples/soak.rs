//! The game-like soak of `docs/performance.md`: swarms sent to new goals again and again,
//! obstacles that move, robots that join and leave, for 30 simulated minutes by default. Prints
//! what the plugin holds, and the process's memory, each simulated minute.
//!
//! `cargo run --release --example soak -- all|last:N|ongoing [SECONDS]`

use bevy_fuzzy_swarm::harness::soak::{Soak, SoakSettings};
use bevy_fuzzy_swarm::prelude::*;

fn main() -> std::process::ExitCode {
    let mut args = std::env::args().skip(1);
    let retention = match args.next().as_deref() {
        None | Some("all") => EpisodeRetention::All,
        Some("ongoing") => EpisodeRetention::Ongoing,
        Some(other) => match other.strip_prefix("last:").and_then(|n| n.parse().ok()) {
            Some(n) => EpisodeRetention::Last(n),
            None => {
                eprintln!("retention: `all`, `last:N` or `ongoing`, not `{other}`");
                return std::process::ExitCode::from(2);
            }
        },
    };
    let seconds = match args.next().map(|s| s.parse::<f32>()) {
        None => 1800.0,
        Some(Ok(s)) if s > 0.0 => s,
        Some(_) => {
            eprintln!("SECONDS: a number of simulated seconds above 0");
            return std::process::ExitCode::from(2);
        }
    };
    let wall = std::time::Instant::now();
    let figures = Soak::new(SoakSettings { seconds, retention, ..Default::default() }).run();
    let mib = |b: Option<u64>| b.map_or("-".into(), |b| format!("{:.1}", b as f64 / 1048576.0));
    println!(
        "retention {retention:?}, {seconds} simulated s, {:.0} s wall",
        wall.elapsed().as_secs_f32()
    );
    println!(
        "| simulated s | episodes started | kept | pairs in contact | robots | entities | resident MiB |"
    );
    println!("|---:|---:|---:|---:|---:|---:|---:|");
    for s in &figures.samples {
        println!(
            "| {:.0} | {} | {} | {} | {} | {} | {} |",
            s.time,
            s.episodes_started,
            s.episodes_kept,
            s.active_pairs,
            s.robots,
            s.entities,
            mib(s.resident_bytes)
        );
    }
    let c = figures.ledger.counts;
    println!(
        "contacts: inter {}, intra {}, obstacle {}, wall {}; goals {}, arrivals {}, robots that joined and left {}",
        c.inter, c.intra, c.obstacle, c.wall, figures.goals, figures.arrivals, figures.churned
    );
    std::process::ExitCode::SUCCESS
}
