//! The game-like soak (`harness::soak`): swarms sent to new goals again and again, obstacles
//! that move, robots that join and leave. What the plugin holds stays flat with a bounded
//! retention, and the contacts are the same whatever the ledger keeps. Its own test binary, so
//! the process's memory is the soak's alone. The full 30 minutes is `examples/soak.rs`.

use bevy_fuzzy_swarm::harness::soak::{Soak, SoakFigures, SoakSettings};
use bevy_fuzzy_swarm::prelude::*;

/// Ten simulated minutes, sampled every half minute.
fn soak(retention: EpisodeRetention) -> SoakFigures {
    Soak::new(SoakSettings { seconds: 600.0, sample_every: 30.0, retention, ..Default::default() })
        .run()
}

#[test]
fn a_long_game_keeps_memory_flat_with_bounded_retention_and_counts_every_contact() {
    // The bounded run first, so the process's memory is not yet the other run's.
    let kept = 50;
    let bounded = soak(EpisodeRetention::Last(kept));
    let all = soak(EpisodeRetention::All);

    // The game did what a game does.
    assert!(bounded.goals >= 6 * 600 / 45, "{} goals", bounded.goals);
    assert!(bounded.arrivals >= 15, "{} arrivals", bounded.arrivals);
    assert!(bounded.churned >= 100, "{}: a robot leaves and one joins every 5 s", bounded.churned);
    let first = bounded.samples[0];
    assert!(bounded.samples.iter().all(|s| s.robots == first.robots), "as many join as leave");
    assert!(bounded.samples.iter().all(|s| s.entities <= first.entities), "no entity is left over");

    // The contacts: some, counted alike whatever is kept, and each message heard once.
    let total = all.ledger.counts.total() as usize;
    assert!(total > 2 * kept, "{total} episodes: too few to test the retention");
    for run in [&bounded, &all] {
        assert_eq!(run.ledger.counts, all.ledger.counts);
        assert_eq!(run.ledger.per_swarm, all.ledger.per_swarm);
        assert_eq!(run.ledger.min_clearance, all.ledger.min_clearance);
        assert_eq!(run.messages.0, total, "a ContactStarted for each episode");
        assert_eq!(
            run.messages.1,
            total - run.ledger.active().count(),
            "a ContactEnded for each end"
        );
    }
    assert_eq!(all.ledger.episodes.len(), total, "every episode kept");
    let last: Vec<_> = all.ledger.episodes.iter().filter(|e| e.end_step.is_some()).collect();
    let bounded_ended: Vec<_> =
        bounded.ledger.episodes.iter().filter(|e| e.end_step.is_some()).collect();
    assert_eq!(bounded_ended, last[last.len() - kept..], "the last {kept} to end");

    // What the plugin holds is bounded at every sample; every episode is held without it.
    for s in &bounded.samples {
        assert!(s.episodes_kept <= kept + s.active_pairs, "{s:?}");
    }
    let grown = all.samples.last().unwrap().episodes_kept - all.samples[0].episodes_kept;
    assert!(grown > kept, "every episode is kept: {grown} more at the end");

    // And the process's memory is flat: after the first minute it grows by less than 8 MiB.
    let resident: Vec<u64> = bounded.samples.iter().filter_map(|s| s.resident_bytes).collect();
    if let [_, warm, .., end] = resident[..] {
        let growth = end.saturating_sub(warm);
        assert!(growth < 8 << 20, "resident memory grew {growth} bytes from the first minute");
    }
}
