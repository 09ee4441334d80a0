use nalgebra::SVector;

/// A swarm seen from outside: its centroid, its radius and the size of its robots.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwarmDisc<const D: usize> {
    /// The centroid `c_s` (eq. 10).
    pub centroid: SVector<f32, D>,
    /// The swarm radius `R_s = max_i |p_i − c_s|` (eq. 11–12), between robot centres.
    pub radius: f32,
    /// The largest robot radius `r` of the swarm.
    pub robot_radius: f32,
    /// The swarm's velocity, the mean of its robots' (zero where unknown): the closing speed
    /// of a [`PairDistance`](super::PairDistance) reads it.
    pub velocity: SVector<f32, D>,
}

impl<const D: usize> SwarmDisc<D> {
    /// The disc of a swarm from its robots' positions and their largest radius, at rest;
    /// `None` for an empty swarm. A one-robot swarm has `radius = 0`.
    pub fn new(positions: &[SVector<f32, D>], robot_radius: f32) -> Option<Self> {
        let centroid = centroid(positions)?;
        let radius = swarm_radius(positions, &centroid);
        Some(Self { centroid, radius, robot_radius, velocity: SVector::zeros() })
    }

    /// The radius of the disc that covers every robot's body: `R_s + r`.
    pub fn outer_radius(&self) -> f32 {
        self.radius + self.robot_radius
    }
}

/// The swarm centroid (eq. 10), or `None` for an empty swarm. Accumulates in `f64`, so it is
/// finite for any finite positions.
pub fn centroid<const D: usize>(positions: &[SVector<f32, D>]) -> Option<SVector<f32, D>> {
    if positions.is_empty() {
        return None;
    }
    let sum = positions.iter().fold(SVector::<f64, D>::zeros(), |acc, p| acc + p.cast::<f64>());
    Some((sum / positions.len() as f64).cast::<f32>())
}

/// The swarm radius (eq. 11–12): the largest distance from `centroid` to a robot centre; 0
/// for an empty or one-robot swarm. Saturates at `f32::MAX`.
pub fn swarm_radius<const D: usize>(
    positions: &[SVector<f32, D>],
    centroid: &SVector<f32, D>,
) -> f32 {
    let c = centroid.cast::<f64>();
    positions
        .iter()
        .map(|p| (p.cast::<f64>() - c).norm())
        .fold(0.0f64, f64::max)
        .min(f64::from(f32::MAX)) as f32
}

/// The effective distance between two swarms: the gap between the discs that cover their
/// robots' bodies,
///
/// ```text
/// d_ij = |c_i − c_j| − (R_i + r_i) − (R_j + r_j)
/// ```
///
/// **Deviation from the paper.** Eq. 14 prints `σ − (R_i − R_j)`, which is not symmetric
/// (`d_ij ≠ d_ji`, so two swarms would disagree on how close they are) and treats robots as
/// points. We subtract both radii and the robots' own size, so `d_ij = d_ji` and `d ≤ 0` means
/// the covering discs touch. Negative when they overlap.
pub fn effective_distance<const D: usize>(a: &SwarmDisc<D>, b: &SwarmDisc<D>) -> f32 {
    SwarmGap::CoveringDiscs.between(a, b)
}

/// How the avoidance force measures the distance between two swarms (eq. 14).
#[derive(
    Debug,
    Clone,
    Copy,
    Default,
    PartialEq,
    Eq,
    serde::Serialize,
    serde::Deserialize,
    bevy::reflect::Reflect,
)]
pub enum SwarmGap {
    /// The gap between the discs covering the robots' bodies ([`effective_distance`]):
    /// the same for both swarms, with the robots' size. The crate's.
    #[default]
    CoveringDiscs,
    /// Eq. 14 as printed: `σ − (R_i − R_j)`, `σ` the centroids' distance and `R` the
    /// swarms' radii (robots as points). Not symmetric: a small swarm beside a large one
    /// sees it nearer than it is seen. Never below [`SwarmGap::CoveringDiscs`]'s value.
    Printed,
}

impl SwarmGap {
    /// The distance from swarm `a` to swarm `b` as this rule measures it (negative where
    /// the covering discs overlap).
    pub fn between<const D: usize>(self, a: &SwarmDisc<D>, b: &SwarmDisc<D>) -> f32 {
        let sigma = (a.centroid.cast::<f64>() - b.centroid.cast::<f64>()).norm();
        let gap = match self {
            SwarmGap::CoveringDiscs => {
                sigma
                    - f64::from(a.radius)
                    - f64::from(a.robot_radius)
                    - f64::from(b.radius)
                    - f64::from(b.robot_radius)
            }
            SwarmGap::Printed => sigma - (f64::from(a.radius) - f64::from(b.radius)),
        };
        gap.clamp(-f64::from(f32::MAX), f64::from(f32::MAX)) as f32
    }
}
