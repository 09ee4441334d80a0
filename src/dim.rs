//! The dimension this build works in: the plane (`bevy_fuzzy_swarm`, on bevy_rapier2d) or
//! space (`bevy_fuzzy_swarm3d`, the same source built with its `dim3` feature on
//! bevy_rapier3d). The plugin is written once over these names; docs/dimensions.md says what
//! each build has.
//!
//! | name | 2-D | 3-D |
//! |---|---|---|
//! | [`Vect`] | `Vec2` | `Vec3` |
//! | [`NaVect`] | `Vector2<f32>` | `Vector3<f32>` |
//! | [`DIM`] | 2 | 3 |
//! | [`Cell`] | `[i32; 2]` | `[i32; 3]` |
//! | [`Coords`] | `(f32, f32)` | `(f32, f32, f32)` |
//! | `rapier` | `bevy_rapier2d` | `bevy_rapier3d` |

use bevy::math::Vec3;
use nalgebra::SVector;

#[cfg(not(feature = "dim3"))]
pub use bevy_rapier2d as rapier;
#[cfg(feature = "dim3")]
pub use bevy_rapier3d as rapier;

/// The number of coordinates of a position.
#[cfg(not(feature = "dim3"))]
pub const DIM: usize = 2;
/// The number of coordinates of a position.
#[cfg(feature = "dim3")]
pub const DIM: usize = 3;

/// A position, velocity or force: `Vec2` in the plane, `Vec3` in space.
#[cfg(not(feature = "dim3"))]
pub type Vect = bevy::math::Vec2;
/// A position, velocity or force: `Vec2` in the plane, `Vec3` in space.
#[cfg(feature = "dim3")]
pub type Vect = bevy::math::Vec3;

/// [`Vect`] in `f64`.
#[cfg(not(feature = "dim3"))]
pub type DVect = bevy::math::DVec2;
/// [`Vect`] in `f64`.
#[cfg(feature = "dim3")]
pub type DVect = bevy::math::DVec3;

/// [`Vect`] as the model (nalgebra) takes it.
pub type NaVect = SVector<f32, DIM>;

/// A point as scene files and formations write it: `(x, y)` in the plane, `(x, y, z)` in
/// space (`Vect::from` reads it).
#[cfg(not(feature = "dim3"))]
pub type Coords = (f32, f32);
/// A point as scene files and formations write it: `(x, y)` in the plane, `(x, y, z)` in
/// space (`Vect::from` reads it).
#[cfg(feature = "dim3")]
pub type Coords = (f32, f32, f32);

/// A grid cell: one integer coordinate an axis.
pub type Cell = [i32; DIM];

/// A body's position from its `Transform`'s translation (the plane drops `z`).
#[inline]
pub fn position(translation: Vec3) -> Vect {
    #[cfg(not(feature = "dim3"))]
    return translation.truncate();
    #[cfg(feature = "dim3")]
    return translation;
}

/// A `Transform`'s translation at `p` (the plane puts it at `z = 0`).
#[inline]
pub fn translation(p: Vect) -> Vec3 {
    #[cfg(not(feature = "dim3"))]
    return p.extend(0.0);
    #[cfg(feature = "dim3")]
    return p;
}

/// [`Vect`] to the model's vector.
#[inline]
pub fn to_na(v: Vect) -> NaVect {
    NaVect::from(v.to_array())
}

/// The model's vector to [`Vect`].
#[inline]
pub fn to_vect(v: NaVect) -> Vect {
    Vect::from_array(v.into())
}

/// A parry pose of a body at `translation` turned by `rotation` (the plane keeps the turn
/// about `z`).
#[inline]
pub fn pose(translation: Vec3, rotation: bevy::math::Quat) -> rapier::parry::math::Pose {
    #[cfg(not(feature = "dim3"))]
    return rapier::parry::math::Pose::new(
        translation.truncate(),
        rotation.to_euler(bevy::math::EulerRot::ZYX).0,
    );
    #[cfg(feature = "dim3")]
    return rapier::parry::math::Pose::from_parts(translation, rotation);
}

/// A parry pose at `p`, not turned.
#[inline]
pub fn pose_at(p: Vect) -> rapier::parry::math::Pose {
    rapier::parry::math::Pose::from_translation(p)
}

/// The cell of size `size` holding `p` (coordinates far outside `i32` clamp).
#[inline]
pub fn cell_of(p: Vect, size: f32) -> Cell {
    let c = (p / size).floor();
    c.to_array().map(|x| x.clamp(-1e9, 1e9) as i32)
}

/// The neighbour cells a cell looks at besides itself in a pass that visits each pair of
/// neighbouring cells once: half of the `3^DIM − 1` (the other half look at it).
#[cfg(not(feature = "dim3"))]
pub const HALF_NEIGHBOURS: [Cell; 4] = [[1, -1], [1, 0], [1, 1], [0, 1]];
/// The neighbour cells a cell looks at besides itself in a pass that visits each pair of
/// neighbouring cells once: half of the `3^DIM − 1` (the other half look at it).
#[cfg(feature = "dim3")]
pub const HALF_NEIGHBOURS: [Cell; 13] = [
    [1, -1, -1],
    [1, -1, 0],
    [1, -1, 1],
    [1, 0, -1],
    [1, 0, 0],
    [1, 0, 1],
    [1, 1, -1],
    [1, 1, 0],
    [1, 1, 1],
    [0, 1, -1],
    [0, 1, 0],
    [0, 1, 1],
    [0, 0, 1],
];

/// `cell + by`, saturating.
#[inline]
pub fn offset(cell: Cell, by: Cell) -> Cell {
    std::array::from_fn(|k| cell[k].saturating_add(by[k]))
}

/// A hash of a cell, well mixed in its high bits.
#[inline]
pub fn cell_hash(cell: Cell) -> u64 {
    const MIX: [u64; 3] = [0x9E37_79B9_7F4A_7C15, 0xC2B2_AE3D_27D4_EB4F, 0xD6E8_FEB8_6659_FD93];
    cell.iter().zip(MIX).fold(0, |h, (&c, m)| h ^ (c as u32 as u64).wrapping_mul(m))
}

/// A box collider of half-extents `half`.
#[inline]
pub fn cuboid(half: Vect) -> rapier::prelude::Collider {
    #[cfg(not(feature = "dim3"))]
    return rapier::prelude::Collider::cuboid(half.x, half.y);
    #[cfg(feature = "dim3")]
    return rapier::prelude::Collider::cuboid(half.x, half.y, half.z);
}

/// The unit vector to the right of a motion `v` of length `speed` (> 0): a quarter turn
/// clockwise in the plane; in space the same turn about the vertical (`v × up`, `up = +z`),
/// and `+x` for a vertical motion (any horizontal side will do: the caller picks the sign).
#[inline]
pub fn right_of(v: Vect, speed: f32) -> Vect {
    #[cfg(not(feature = "dim3"))]
    return Vect::new(v.y, -v.x) / speed;
    #[cfg(feature = "dim3")]
    {
        let _ = speed;
        Vect::new(v.y, -v.x, 0.0).try_normalize().unwrap_or(Vect::X)
    }
}

/// `v` in `f64` (exact).
#[inline]
pub fn wide(v: Vect) -> DVect {
    DVect::from(v)
}

/// `v` rounded to `f32`.
#[inline]
pub fn narrow(v: DVect) -> Vect {
    #[cfg(not(feature = "dim3"))]
    return v.as_vec2();
    #[cfg(feature = "dim3")]
    return v.as_vec3();
}

/// A translation at `p`; the plane keeps the layer `z` (a body's own depth), space takes `p`'s.
#[inline]
pub fn translation_at(p: Vect, z: f32) -> Vec3 {
    #[cfg(not(feature = "dim3"))]
    return p.extend(z);
    #[cfg(feature = "dim3")]
    {
        let _ = z;
        p
    }
}

/// A planar point of the model (a formation's template) in this build's space: itself in
/// the plane, at `z = 0` in space (a horizontal shape).
#[inline]
pub fn from_planar(p: &nalgebra::Vector2<f32>) -> NaVect {
    let mut v = NaVect::zeros();
    v[0] = p.x;
    v[1] = p.y;
    v
}

/// `p` as scene messages write it: `(x, y)` or `(x, y, z)`.
pub fn show(p: Vect) -> String {
    let parts: Vec<String> = p.to_array().iter().map(|c| c.to_string()).collect();
    format!("({})", parts.join(", "))
}

/// `p` to one decimal: `(x.x, y.y)` or `(x.x, y.y, z.z)`.
pub fn show_1(p: Vect) -> String {
    let parts: Vec<String> = p.to_array().iter().map(|c| format!("{c:.1}")).collect();
    format!("({})", parts.join(", "))
}

/// The box `0..size` as scene messages write it: `(0..w, 0..h)` or `(0..w, 0..h, 0..d)`.
pub fn show_extent(size: Vect) -> String {
    let parts: Vec<String> = size.to_array().iter().map(|c| format!("0..{c}")).collect();
    format!("({})", parts.join(", "))
}

/// No turn, as Rapier's queries take a shape's rotation: an angle of 0 in the plane, the
/// identity quaternion in space.
#[cfg(not(feature = "dim3"))]
pub const NO_TURN: f32 = 0.0;
/// No turn, as Rapier's queries take a shape's rotation: an angle of 0 in the plane, the
/// identity quaternion in space.
#[cfg(feature = "dim3")]
pub const NO_TURN: bevy::math::Quat = bevy::math::Quat::IDENTITY;

/// The horizontal part of `v`: itself in the plane, its `(x, y)` in space.
#[inline]
pub fn horizontal(v: Vect) -> bevy::math::Vec2 {
    #[cfg(not(feature = "dim3"))]
    return v;
    #[cfg(feature = "dim3")]
    return v.truncate();
}

/// `v` with its horizontal part replaced by `h` (its height kept, in space).
#[inline]
pub fn with_horizontal(v: Vect, h: bevy::math::Vec2) -> Vect {
    #[cfg(not(feature = "dim3"))]
    {
        let _ = v;
        h
    }
    #[cfg(feature = "dim3")]
    return h.extend(v.z);
}
