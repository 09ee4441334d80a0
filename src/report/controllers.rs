//! A scene's fuzzy systems as a table (`controllers.csv`) and as `.fis` / `.fll` files.

use crate::fuzzy::{ImportedSystem, Peaks};
use crate::scene::SwarmScene;

/// One fuzzy system of a scene: who uses it, which system it is, and its partition.
#[derive(Debug, Clone)]
pub struct ControllerCurve {
    /// `scene` for the scene-level system, or the name of a swarm that overrides it.
    pub owner: String,
    /// `internal`, `goal`, `avoidance` or `obstacle`.
    pub system: &'static str,
    /// The partition.
    pub peaks: Peaks,
}

/// The systems a scene uses after defaults and overrides: the scene-level four, then one
/// for every swarm whose system differs from the scene's.
pub fn scene_controllers(scene: &SwarmScene) -> Vec<ControllerCurve> {
    let systems = |c: &crate::model::SwarmControllers| {
        [
            ("internal", c.internal.system.clone()),
            ("goal", c.goal.system.clone()),
            ("avoidance", c.avoidance.system.clone()),
            ("obstacle", c.obstacle.system.clone()),
        ]
    };
    let base = systems(&scene.controllers);
    let mut curves: Vec<ControllerCurve> = base
        .iter()
        .map(|(system, peaks)| ControllerCurve {
            owner: "scene".into(),
            system,
            peaks: peaks.clone(),
        })
        .collect();
    for swarm in &scene.swarms {
        for ((system, peaks), (_, scene_peaks)) in
            systems(&swarm.controllers).into_iter().zip(&base)
        {
            if &peaks != scene_peaks {
                curves.push(ControllerCurve { owner: swarm.name.clone(), system, peaks });
            }
        }
    }
    curves
}

/// The inputs a curve is tabulated at: 201 evenly spaced over the domain widened by a
/// quarter on either side, plus every peak, in increasing order.
pub fn sample_inputs(peaks: &Peaks) -> Vec<f32> {
    // An imported system over its own input range (its table's thousands of points are no
    // peaks to show).
    let (lo, hi) = match peaks.source() {
        Some(system) => (system.input.range.0 as f32, system.input.range.1 as f32),
        None => peaks.domain(),
    };
    let margin = (hi - lo) / 4.0;
    let (a, b) = (lo - margin, hi + margin);
    let mut u: Vec<f32> = (0..=200).map(|k| a + (b - a) * k as f32 / 200.0).collect();
    if peaks.source().is_none() {
        u.extend_from_slice(peaks.input());
    }
    u.sort_by(f32::total_cmp);
    u.dedup();
    u
}

/// `controllers.csv`: `swarm,system,u,f`.
pub fn controllers_csv(curves: &[ControllerCurve]) -> String {
    let mut out = Vec::new();
    {
        let mut w = super::recorder::csv_writer(&mut out);
        let mut fields: [String; 4] = Default::default();
        let record = |w: &mut csv::Writer<_>, fields: &[String]| {
            w.write_record(fields).expect("writing to memory cannot fail");
        };
        record(&mut w, &["swarm", "system", "u", "f"].map(String::from));
        for c in curves {
            super::recorder::set_field(&mut fields[0], &c.owner);
            super::recorder::set_field(&mut fields[1], c.system);
            for u in sample_inputs(&c.peaks) {
                super::recorder::set_field(&mut fields[2], u);
                super::recorder::set_field(&mut fields[3], c.peaks.eval(u));
                record(&mut w, &fields);
            }
        }
        w.flush().expect("writing to memory cannot fail");
    }
    String::from_utf8(out).expect("the fields are UTF-8")
}

/// Every system of a scene as `.fis` and `.fll` files: `(file name, text)`, named
/// `OWNER-SYSTEM.fis` / `.fll`. An imported system is written as it was read; a built-in
/// curve as the Sugeno system it is ([`ImportedSystem::from_peaks`]).
pub fn export_controllers(curves: &[ControllerCurve]) -> Vec<(String, String)> {
    let mut files = Vec::new();
    for c in curves {
        let name = format!("{}-{}", c.owner, c.system);
        let system = match c.peaks.source() {
            Some(system) => system.clone(),
            None => ImportedSystem::from_peaks(&c.peaks, &name),
        };
        let stem: String = name
            .chars()
            .map(|ch| if ch.is_alphanumeric() || ch == '-' || ch == '_' { ch } else { '_' })
            .collect();
        files.push((format!("{stem}.fis"), system.to_fis()));
        files.push((format!("{stem}.fll"), system.to_fll()));
    }
    files
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_swarm_named_with_a_comma_is_one_field_of_controllers_csv() {
        let peaks = Peaks::new(vec![0.0, 1.0], vec![0.0, 2.0]).unwrap();
        let curves = [ControllerCurve { owner: "a,b".into(), system: "goal", peaks }];
        let text = controllers_csv(&curves);
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some("swarm,system,u,f"));
        let row = lines.next().unwrap();
        assert!(row.starts_with("\"a,b\",goal,"), "{row}");
        assert_eq!(row.matches(',').count(), 4, "{row}");
    }
}
