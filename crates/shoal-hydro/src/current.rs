//! Ocean current fields (docs/theory.md §4,
//! "Currents and their estimation"): the earth-frame water velocity `V_c(x, y, z, t)`
//! (m/s) every vehicle moves through.
//!
//! One small trait, [`CurrentField`] (`velocity` at a position, depth and
//! time, and a bound on the speed for `check`), and the fields a scenario
//! composes in a [`Current`] (their sum, in order):
//!
//! | field | `V_c` |
//! |---|---|
//! | [`Part::Constant`] | `c` |
//! | [`Shear`] | `c_s · s(z)`: linear `s = 1 − z/H`, or power law `s = ((H − z)/H)^k` (`k = 1/7`, the seventh-power law of tidal boundary layers; Soulsby, *Dynamics of Marine Sands*, 1997, §3.3), `z` clamped to `[0, H]` |
//! | [`Tidal`] | `A cos(2πt/T + φ) · (cos θ, sin θ)`: a rectilinear tide, `T = 44 712 s` (M2, 12.42 h) by default |
//! | [`DoubleGyre`] | the standard double gyre (Shadden, Lekien & Marsden, Physica D 212, 2005): with `x̃ = (x − x₀)/L`, `ỹ = (y − y₀)/L`, `f = ε sin(ωt) x̃² + (1 − 2ε sin ωt) x̃`, `u = −U sin(πf) cos(πỹ)`, `v = U cos(πf) sin(πỹ) ∂f/∂x̃` (two counter-rotating gyres on `[0, 2L] × [0, L]` whose dividing line oscillates with period `2π/ω`) |
//!
//! The fields are analytic, so every RK4 stage sees the current where the
//! vehicle is at that stage's time ([`Water`]). A field that is the same
//! everywhere and always ([`Current::uniform`]) takes the engine's old
//! constant-current path, bit for bit.
//!
//! Not modelled: the water's own acceleration. Vessels feel the current
//! through their relative velocity `ν_r = ν − R(ψ)ᵀV_c` with
//! `ν̇ = ν̇_r − S(r)ν_c`, exact for a constant current; a varying one adds
//! `R(ψ)ᵀ DV_c/Dt` (and the Froude–Krylov force it implies), which is below
//! 1e-4 m/s² for tides (`2πA/T`) and km-scale gyres at 0.3 m/s, against
//! vehicle accelerations of 1e-2 m/s². The double gyre's formula is used
//! for every `x̃` wrapped into `[0, 2)` (periodic in `x`; the velocity jumps
//! by at most `4|ε|U` across `x = x₀ + 2kL` when `ε ≠ 0`), and is periodic in
//! `y` with period `2L` by itself.

use crate::lanes::Lanes;
use crate::HydroError;
use std::f64::consts::PI;

/// A current field: the earth-frame water velocity (m/s) at `(x, y)` (m),
/// depth `z` (m, positive down) and time `t` (s).
pub trait CurrentField: Send + Sync + core::fmt::Debug {
    /// `V_c(x, y, z, t) = [c_x, c_y]` (m/s).
    fn velocity(&self, x: f64, y: f64, z: f64, t: f64) -> [f64; 2];
    /// A bound on `‖V_c‖` anywhere and at any time (m/s): what `check`
    /// compares with the vehicles' speeds and the sign term's authority.
    fn max_speed(&self) -> f64;
}

/// A depth-shear profile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Profile {
    /// `s(z) = 1 − z/H`: from the surface value to 0 at the bottom.
    Linear,
    /// `s(z) = ((H − z)/H)^k`.
    Power(f64),
}

/// A current varying with depth only: `c_s · s(z)` over water of depth `H`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shear {
    /// Velocity at the surface (m/s).
    pub surface: [f64; 2],
    /// Water depth `H` (m) at which the current vanishes.
    pub water_depth: f64,
    /// How it falls off with depth.
    pub profile: Profile,
}

impl Shear {
    /// The seventh-power law's exponent.
    pub const SEVENTH: f64 = 1.0 / 7.0;

    fn factor(&self, z: f64) -> f64 {
        let rest =
            ((self.water_depth - z.clamp(0.0, self.water_depth)) / self.water_depth).max(0.0);
        match self.profile {
            Profile::Linear => rest,
            Profile::Power(k) => rest.powf(k),
        }
    }
}

impl CurrentField for Shear {
    fn velocity(&self, _x: f64, _y: f64, z: f64, _t: f64) -> [f64; 2] {
        let s = self.factor(z);
        [self.surface[0] * s, self.surface[1] * s]
    }
    fn max_speed(&self) -> f64 {
        self.surface[0].hypot(self.surface[1])
    }
}

/// A rectilinear tidal current `A cos(2πt/T + φ)` along direction `θ`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tidal {
    /// Peak speed `A` (m/s).
    pub amplitude: f64,
    /// Direction `θ` of the flood (rad, from the x axis towards y).
    pub direction: f64,
    /// Period `T` (s).
    pub period: f64,
    /// Phase `φ` (rad) at `t = 0`.
    pub phase: f64,
}

impl Tidal {
    /// The principal lunar semidiurnal (M2) period, 12.42 h (s).
    pub const M2: f64 = 44_712.0;
}

impl CurrentField for Tidal {
    fn velocity(&self, _x: f64, _y: f64, _z: f64, t: f64) -> [f64; 2] {
        let a = self.amplitude * (2.0 * PI * t / self.period + self.phase).cos();
        [a * self.direction.cos(), a * self.direction.sin()]
    }
    fn max_speed(&self) -> f64 {
        self.amplitude.abs()
    }
}

/// The standard double-gyre field (module table).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DoubleGyre {
    /// Speed scale `U` (m/s): the peak of `|u|`.
    pub speed: f64,
    /// Length scale `L` (m): each gyre is `L × L`.
    pub scale: f64,
    /// Oscillation amplitude `ε` of the dividing line (0 = steady).
    pub epsilon: f64,
    /// Oscillation period `2π/ω` (s).
    pub period: f64,
    /// The domain's corner `(x₀, y₀)` (m).
    pub origin: [f64; 2],
}

impl CurrentField for DoubleGyre {
    fn velocity(&self, x: f64, y: f64, _z: f64, t: f64) -> [f64; 2] {
        let xs = ((x - self.origin[0]) / self.scale).rem_euclid(2.0);
        let ys = (y - self.origin[1]) / self.scale;
        let s = self.epsilon * (2.0 * PI * t / self.period).sin();
        let f = s * xs * xs + (1.0 - 2.0 * s) * xs;
        let df = 2.0 * s * xs + 1.0 - 2.0 * s;
        let (sf, cf) = (PI * f).sin_cos();
        let (sy, cy) = (PI * ys).sin_cos();
        [-self.speed * sf * cy, self.speed * cf * sy * df]
    }
    fn max_speed(&self) -> f64 {
        self.speed.abs() * 1.0f64.hypot(1.0 + 2.0 * self.epsilon.abs())
    }
}

/// One field of a [`Current`].
#[derive(Debug, Clone, PartialEq)]
pub enum Part {
    /// The same velocity everywhere and always (m/s).
    Constant([f64; 2]),
    /// Depth shear.
    Shear(Shear),
    /// A tide.
    Tidal(Tidal),
    /// A double gyre.
    DoubleGyre(DoubleGyre),
    /// A field defined outside this crate.
    Field(Field),
}

/// A [`CurrentField`] defined outside this crate, as a [`Part`] of a
/// [`Current`] (shared, so that a scenario's current clones cheaply; two
/// are equal when they are the same field).
#[derive(Debug, Clone)]
pub struct Field(pub std::sync::Arc<dyn CurrentField>);

impl PartialEq for Field {
    fn eq(&self, other: &Self) -> bool {
        std::sync::Arc::ptr_eq(&self.0, &other.0)
    }
}

impl CurrentField for Part {
    fn velocity(&self, x: f64, y: f64, z: f64, t: f64) -> [f64; 2] {
        match self {
            Part::Constant(c) => *c,
            Part::Shear(f) => f.velocity(x, y, z, t),
            Part::Tidal(f) => f.velocity(x, y, z, t),
            Part::DoubleGyre(f) => f.velocity(x, y, z, t),
            Part::Field(f) => f.0.velocity(x, y, z, t),
        }
    }
    fn max_speed(&self) -> f64 {
        match self {
            Part::Constant(c) => c[0].hypot(c[1]),
            Part::Shear(f) => f.max_speed(),
            Part::Tidal(f) => f.max_speed(),
            Part::DoubleGyre(f) => f.max_speed(),
            Part::Field(f) => f.0.max_speed(),
        }
    }
}

impl Part {
    /// Checks that every number is finite and every length and period
    /// positive, naming the offending one.
    fn validate(&self) -> Result<(), HydroError> {
        let finite = |name: &'static str, value: f64| {
            if value.is_finite() {
                Ok(())
            } else {
                Err(HydroError::NotFinite { name, value })
            }
        };
        let positive = |name: &'static str, value: f64| {
            finite(name, value)?;
            if value > 0.0 {
                Ok(())
            } else {
                Err(HydroError::NotPositive { name, value })
            }
        };
        match self {
            Part::Constant(c) => {
                finite("velocity[0]", c[0])?;
                finite("velocity[1]", c[1])
            }
            &Part::Shear(s) => {
                finite("surface[0]", s.surface[0])?;
                finite("surface[1]", s.surface[1])?;
                positive("water_depth", s.water_depth)?;
                match s.profile {
                    Profile::Linear => Ok(()),
                    Profile::Power(k) => positive("exponent", k),
                }
            }
            &Part::Tidal(t) => {
                finite("amplitude", t.amplitude)?;
                finite("direction", t.direction)?;
                positive("period", t.period)?;
                finite("phase", t.phase)
            }
            &Part::DoubleGyre(g) => {
                finite("speed", g.speed)?;
                positive("scale", g.scale)?;
                finite("epsilon", g.epsilon)?;
                positive("period", g.period)?;
                finite("origin[0]", g.origin[0])?;
                finite("origin[1]", g.origin[1])
            }
            // Its own ranges are its constructor's; the bound `check` uses
            // must be a number.
            Part::Field(f) => finite("max_speed", f.0.max_speed()),
        }
    }
}

/// The current a scenario sets: the sum of its parts, in order (none: still
/// water).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Current {
    parts: Vec<Part>,
    /// The sum when every part is constant.
    uniform: Option<[f64; 2]>,
}

impl Current {
    /// Still water.
    pub fn still() -> Self {
        Self::constant([0.0, 0.0])
    }

    /// The same velocity everywhere and always.
    pub fn constant(c: [f64; 2]) -> Self {
        Self {
            parts: vec![Part::Constant(c)],
            uniform: Some(c),
        }
    }

    /// The sum of `parts` (each validated; the error names the field).
    pub fn new(parts: Vec<Part>) -> Result<Self, (usize, HydroError)> {
        for (k, p) in parts.iter().enumerate() {
            p.validate().map_err(|e| (k, e))?;
        }
        // The sum of the constants (the first as it is, so one constant part
        // keeps its bits, signed zeros included), when nothing else varies.
        let uniform = parts
            .iter()
            .try_fold(None::<[f64; 2]>, |acc, p| match (acc, p) {
                (None, Part::Constant(c)) => Some(Some(*c)),
                (Some(u), Part::Constant(c)) => Some(Some([u[0] + c[0], u[1] + c[1]])),
                _ => None,
            })
            .map(|u| u.unwrap_or([0.0, 0.0]));
        Ok(Self { parts, uniform })
    }

    /// The parts, in order.
    pub fn parts(&self) -> &[Part] {
        &self.parts
    }

    /// The velocity when the field is the same everywhere and always.
    #[inline]
    pub fn uniform(&self) -> Option<[f64; 2]> {
        self.uniform
    }

    /// Whether the water is still everywhere and always.
    pub fn is_still(&self) -> bool {
        self.uniform == Some([0.0, 0.0])
    }
}

impl CurrentField for Current {
    fn velocity(&self, x: f64, y: f64, z: f64, t: f64) -> [f64; 2] {
        if let Some(u) = self.uniform {
            return u;
        }
        let mut v = [0.0, 0.0];
        for p in &self.parts {
            let c = p.velocity(x, y, z, t);
            v = [v[0] + c[0], v[1] + c[1]];
        }
        v
    }
    fn max_speed(&self) -> f64 {
        if let Some(u) = self.uniform {
            return u[0].hypot(u[1]);
        }
        self.parts.iter().map(|p| p.max_speed()).sum()
    }
}

/// The water one integration step runs in: a [`Current`] seen from the
/// step's start time `t` at the fleet's depth, or a uniform velocity.
/// Each RK4 stage asks it for the current where that stage puts the
/// vehicle ([`Water::at`], [`Water::at_depth`]).
#[derive(Debug, Clone, Copy)]
pub struct Water<'a> {
    field: Option<&'a Current>,
    uniform: [f64; 2],
    t: f64,
    depth: f64,
}

impl Water<'static> {
    /// Still water.
    pub const STILL: Water<'static> = Water {
        field: None,
        uniform: [0.0, 0.0],
        t: 0.0,
        depth: 0.0,
    };

    /// The same velocity everywhere and always.
    pub fn uniform(c: [f64; 2]) -> Self {
        Water {
            uniform: c,
            ..Self::STILL
        }
    }
}

impl<'a> Water<'a> {
    /// `current` over a step starting at time `t` (s), for vehicles at
    /// depth `depth` (m).
    pub fn of(current: &'a Current, t: f64, depth: f64) -> Self {
        match current.uniform() {
            Some(c) => Water {
                uniform: c,
                t,
                depth,
                field: None,
            },
            None => Water {
                field: Some(current),
                uniform: [0.0, 0.0],
                t,
                depth,
            },
        }
    }

    /// The velocity when it is the same everywhere and over the step.
    #[inline(always)]
    pub fn constant(&self) -> Option<[f64; 2]> {
        match self.field {
            None => Some(self.uniform),
            Some(_) => None,
        }
    }

    /// The current at `(x, y)`, `offset` seconds into the step.
    #[inline]
    pub fn at(&self, x: f64, y: f64, offset: f64) -> [f64; 2] {
        match self.field {
            None => self.uniform,
            Some(f) => f.velocity(x, y, self.depth, self.t + offset),
        }
    }

    /// The current at `(x, y)` and the vehicle's own depth `z` (m; 3-D
    /// vehicles, which do not fly at the fleet's depth), `offset` seconds
    /// into the step.
    #[inline]
    pub fn at_depth(&self, x: f64, y: f64, z: f64, offset: f64) -> [f64; 2] {
        match self.field {
            None => self.uniform,
            Some(f) => f.velocity(x, y, z, self.t + offset),
        }
    }

    /// [`Water::at_depth`] for one vehicle per lane (each lane's value is
    /// `at_depth` of that vehicle, bit for bit).
    #[inline(always)]
    pub(crate) fn at_depth_lanes<L: Lanes>(&self, x: L, y: L, z: L, offset: f64) -> [L; 2] {
        match self.field {
            None => self.uniform.map(L::splat),
            Some(f) => {
                let [cx, cy, _] = L::map3([x, y, z], |[x, y, z]| {
                    let c = f.velocity(x, y, z, self.t + offset);
                    [c[0], c[1], 0.0]
                });
                [cx, cy]
            }
        }
    }

    /// The current a vehicle per lane at `(x, y)` sees `offset` seconds
    /// into the step, or `None` in still water (the models' cheaper path).
    /// A uniform current gives every lane the same value.
    #[inline(always)]
    pub(crate) fn stage<L: Lanes>(&self, x: L, y: L, offset: f64) -> Option<[L; 2]> {
        match self.field {
            None if self.uniform == [0.0, 0.0] => None,
            None => Some(self.uniform.map(L::splat)),
            Some(f) => {
                let [cx, cy, _] = L::map3([x, y, L::splat(0.0)], |[x, y, _]| {
                    let c = f.velocity(x, y, self.depth, self.t + offset);
                    [c[0], c[1], 0.0]
                });
                Some([cx, cy])
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn gyre(epsilon: f64) -> DoubleGyre {
        DoubleGyre {
            speed: 0.3,
            scale: 500.0,
            epsilon,
            period: 3600.0,
            origin: [0.0, 0.0],
        }
    }

    #[test]
    fn a_single_constant_part_is_uniform_bit_for_bit() {
        let c = [0.15, 0.13];
        let cur = Current::new(vec![Part::Constant(c)]).unwrap();
        assert_eq!(cur.uniform(), Some(c));
        assert_eq!(Current::constant(c), cur);
        assert_eq!(Water::of(&cur, 5.0, 20.0).constant(), Some(c));
        let two =
            Current::new(vec![Part::Constant([0.1, 0.0]), Part::Constant([0.0, 0.2])]).unwrap();
        assert_eq!(two.uniform(), Some([0.1, 0.2]));
        assert!(Current::still().is_still());
    }

    #[test]
    fn shear_profiles_fall_from_the_surface_to_the_bottom() {
        let lin = Shear {
            surface: [0.4, 0.0],
            water_depth: 40.0,
            profile: Profile::Linear,
        };
        assert_eq!(lin.velocity(0.0, 0.0, 0.0, 0.0), [0.4, 0.0]);
        assert!((lin.velocity(0.0, 0.0, 20.0, 0.0)[0] - 0.2).abs() < 1e-15);
        assert_eq!(lin.velocity(0.0, 0.0, 50.0, 0.0), [0.0, 0.0]);
        assert_eq!(lin.velocity(0.0, 0.0, -3.0, 0.0), [0.4, 0.0]);
        let pow = Shear {
            profile: Profile::Power(Shear::SEVENTH),
            ..lin
        };
        // Half depth: (1/2)^(1/7) = 0.9057.
        assert!(
            (pow.velocity(0.0, 0.0, 20.0, 0.0)[0] - 0.4 * 0.5f64.powf(1.0 / 7.0)).abs() < 1e-15
        );
    }

    #[test]
    fn the_tide_reverses_every_half_period() {
        let t = Tidal {
            amplitude: 0.3,
            direction: PI / 2.0,
            period: Tidal::M2,
            phase: 0.0,
        };
        let v0 = t.velocity(0.0, 0.0, 0.0, 0.0);
        let v_half = t.velocity(0.0, 0.0, 0.0, Tidal::M2 / 2.0);
        assert!(v0[0].abs() < 1e-15 && (v0[1] - 0.3).abs() < 1e-15);
        assert!((v_half[1] + 0.3).abs() < 1e-12);
        assert!(t.velocity(0.0, 0.0, 0.0, Tidal::M2 / 4.0)[1].abs() < 1e-12);
    }

    #[test]
    fn the_steady_double_gyre_has_its_textbook_stream_function() {
        // ε = 0: ψ = (UL/π) sin(πx̃) sin(πỹ), u = −∂ψ/∂y, v = ∂ψ/∂x.
        let g = gyre(0.0);
        let psi =
            |x: f64, y: f64| 0.3 * 500.0 / PI * (PI * x / 500.0).sin() * (PI * y / 500.0).sin();
        let d = 1e-3;
        for (x, y) in [(120.0, 80.0), (640.0, 310.0), (999.0, 499.0)] {
            let v = g.velocity(x, y, 0.0, 0.0);
            let u_fd = -(psi(x, y + d) - psi(x, y - d)) / (2.0 * d);
            let v_fd = (psi(x + d, y) - psi(x - d, y)) / (2.0 * d);
            assert!(
                (v[0] - u_fd).abs() < 1e-8 && (v[1] - v_fd).abs() < 1e-8,
                "{v:?}"
            );
        }
        // The centres of the gyres are still; the dividing line x = L has
        // no cross flow.
        assert!(g
            .velocity(250.0, 250.0, 0.0, 0.0)
            .iter()
            .all(|c| c.abs() < 1e-15));
        assert!(g.velocity(500.0, 100.0, 0.0, 0.0)[0].abs() < 1e-15);
    }

    #[test]
    fn invalid_parts_are_refused_with_their_index_and_field() {
        let bad = Current::new(vec![
            Part::Constant([0.1, 0.0]),
            Part::Tidal(Tidal {
                amplitude: 0.3,
                direction: 0.0,
                period: 0.0,
                phase: 0.0,
            }),
        ]);
        match bad {
            Err((1, HydroError::NotPositive { name: "period", .. })) => {}
            other => panic!("{other:?}"),
        }
        assert!(Current::new(vec![Part::Constant([f64::NAN, 0.0])]).is_err());
    }

    #[test]
    fn lanes_see_each_vehicle_s_own_current() {
        use crate::lanes::f64x4;
        let cur = Current::new(vec![Part::DoubleGyre(gyre(0.1))]).unwrap();
        let w = Water::of(&cur, 100.0, 0.0);
        let xs = [10.0, 300.0, 700.0, 950.0];
        let ys = [40.0, 260.0, 120.0, 480.0];
        let [cx, cy] = w
            .stage(f64x4::new(xs), f64x4::new(ys), 0.5)
            .expect("a field");
        for k in 0..4 {
            let one = w.at(xs[k], ys[k], 0.5);
            assert_eq!([cx.lane(k), cy.lane(k)], one);
        }
        assert!(Water::STILL.stage(1.0f64, 2.0, 0.0).is_none());
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]
        /// Every field stays within its stated speed bound.
        #[test]
        fn speeds_stay_within_the_bound(
            x in -3000.0f64..3000.0, y in -3000.0f64..3000.0, z in -10.0f64..100.0,
            t in 0.0f64..1e5, eps in -0.3f64..0.3,
        ) {
            let cur = Current::new(vec![
                Part::Constant([0.05, -0.02]),
                Part::Shear(Shear { surface: [0.1, 0.2], water_depth: 60.0, profile: Profile::Power(Shear::SEVENTH) }),
                Part::Tidal(Tidal { amplitude: 0.3, direction: 1.0, period: Tidal::M2, phase: 0.4 }),
                Part::DoubleGyre(gyre(eps)),
            ]).unwrap();
            let v = cur.velocity(x, y, z, t);
            prop_assert!(v[0].hypot(v[1]) <= cur.max_speed() * (1.0 + 1e-12));
        }
    }
}
