//! The laws a scenario file can name, and the runner's one static-dispatch
//! point ([`LawChoice::with`]): the only place that turns a scenario's law
//! into a concrete type. Everything else — the engine, `check`, the plots —
//! asks the law itself what it is (its name, order, neighbourhood rule)
//! through [`Law`] and [`Theorem`].
//!
//! Adding a law to the runner is one variant of [`LawKind`] (its file name)
//! and one arm in [`LawChoice::with`]; the law itself lives in its own
//! crate or in `shoal-consensus` (docs/architecture.md, "How to extend").

use shoal_consensus::{Law, LawA, LawB, LawC, LawF, LawS, Neighbourhood, Order, SignFn, Theorem};

/// The built-in laws, by the name a scenario file gives in `law.kind`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LawKind {
    /// Law F.
    F,
    /// Law A.
    A,
    /// Law B.
    B,
    /// Law S.
    S,
    /// Law C.
    C,
}

impl LawKind {
    /// Every built-in law with its file name.
    pub const ALL: [(&'static str, LawKind); 5] = [
        ("F", LawKind::F),
        ("A", LawKind::A),
        ("B", LawKind::B),
        ("S", LawKind::S),
        ("C", LawKind::C),
    ];

    /// The law named `name` in a file (either case).
    pub fn parse(name: &str) -> Option<Self> {
        Self::ALL
            .iter()
            .find(|(n, _)| n.eq_ignore_ascii_case(name))
            .map(|&(_, k)| k)
    }
}

/// The law and its gains, as read from a scenario (unused gains are 0).
#[derive(Debug, Clone, Copy)]
pub struct LawChoice {
    /// Which law.
    pub kind: LawKind,
    /// α.
    pub alpha: f64,
    /// β.
    pub beta: f64,
    /// γ.
    pub gamma: f64,
    /// Sign function.
    pub sign: SignFn,
    /// Sensing radius (S, C).
    pub radius: f64,
}

/// What to do with a concrete law: [`LawChoice::with`] calls
/// [`UseLaw::with`] with the law the scenario names.
pub trait UseLaw {
    /// What the use returns.
    type Out;
    /// Uses the concrete law.
    fn with<L: Law<2> + Law<3> + Theorem + Copy + Send>(self, law: L) -> Self::Out;
}

impl LawChoice {
    /// Calls `u` with the concrete law (the one dispatch point).
    pub fn with<U: UseLaw>(&self, u: U) -> U::Out {
        let (alpha, beta, gamma, sign, radius) =
            (self.alpha, self.beta, self.gamma, self.sign, self.radius);
        match self.kind {
            LawKind::F => u.with(LawF { alpha, beta, sign }),
            LawKind::A => u.with(LawA { beta, sign }),
            LawKind::B => u.with(LawB {
                alpha,
                beta,
                gamma,
                sign,
            }),
            LawKind::S => u.with(LawS {
                alpha,
                beta,
                gamma,
                sign,
            }),
            LawKind::C => u.with(LawC {
                alpha,
                beta,
                radius,
                sign,
            }),
        }
    }

    /// The gains this law has, as files name them (law C has no γ, law A
    /// no α).
    pub fn gains(&self) -> Vec<(&'static str, f64)> {
        let (a, b, g, r) = (
            ("alpha", self.alpha),
            ("beta", self.beta),
            ("gamma", self.gamma),
            ("radius", self.radius),
        );
        match self.kind {
            LawKind::F => vec![a, b],
            LawKind::A => vec![b],
            LawKind::B => vec![a, b, g],
            LawKind::S => vec![a, b, g, r],
            LawKind::C => vec![a, b, r],
        }
    }

    /// The law's name ([`Law::name`]).
    pub fn name(&self) -> &'static str {
        self.declared().0
    }

    /// The law's order ([`Law::order`]).
    pub fn order(&self) -> Order {
        self.declared().1
    }

    /// The law's neighbourhood rule ([`Law::neighbourhood`]).
    pub fn neighbourhood(&self) -> Neighbourhood {
        self.declared().2
    }

    fn declared(&self) -> (&'static str, Order, Neighbourhood) {
        struct Declared;
        impl UseLaw for Declared {
            type Out = (&'static str, Order, Neighbourhood);
            fn with<L: Law<2> + Law<3> + Theorem + Copy + Send>(self, law: L) -> Self::Out {
                (
                    Law::<2>::name(&law),
                    Law::<2>::order(&law),
                    Law::<2>::neighbourhood(&law),
                )
            }
        }
        self.with(Declared)
    }
}
